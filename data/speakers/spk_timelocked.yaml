# A synthetic French speaker with a time-locked anticipation strategy (the paper's speaker "Bl"):
# a gesture starts a constant interval before its segment whatever precedes it, and moves fast.
# Every key is optional (defaults in simulator/speaker.h). Values in mm, times in ms.
speaker: {id: spk_timelocked, language: fr}
strategy: time_locked
anticipation:
  lead_ms: 75                   # onset this long before the segment's acoustic onset
closure_mm: 3.5
rest: {LA: 4.5, PR: 0.0, ST: 0.0, JA: 1.0}
vowels:
  LA: [7.0, 8.0, 10.0, 11.5, 14.0, 16.0, 19.0]
  JA: [2.5, 3.5, 5.0, 6.0, 7.5, 9.5, 12.0]
  PR_rounded: [8.0, 7.5, 7.0, 6.5, 5.5, 4.5, 3.5]
  ST_spread: [8.0, 7.0, 5.5, 4.5, 3.5, 2.5, 2.0]
  PR_unrounded: -1.5
  ST_rounded: 0.5
  ST_back_unrounded: 1.0
  rounded_LA_scale: 0.7
  nasal_LA_scale: 0.9
consonants:
  bilabial_overshoot_mm: 3.5
  labiodental_LA: 5.5
  obstruent_JA: 2.0
  postalveolar_PR: 5.0
dynamics:
  vowel_stiffness_per_s: {LA: 42, PR: 45, ST: 36, JA: 34}
  bilabial_stiffness_per_s: 85
  labiodental_stiffness_per_s: 65
  consonant_stiffness_per_s: 45
  silence_stiffness_per_s: 14
  min_stiffness_per_s: 8
coupling: {ST_per_PR: 0.6}
variability:
  target_sd_mm: {LA: 0.45, PR: 0.3, ST: 0.3, JA: 0.35}
  onset_sd_ms: 6
  stiffness_sd: 0.06
  duration_jitter: 0.1
rate: {min: 0.9, max: 1.1}
face:
  mouth_width_mm: 48
  scale: 0.97
  head_rotation_deg: 0.8
  head_translation_mm: 1.2
