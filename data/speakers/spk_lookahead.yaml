# A synthetic French speaker with a look-ahead anticipation strategy (the paper's speaker "Od"):
# a gesture towards a phone's target starts as soon as the previous phone constraining the same
# parameter ends, and spreads over the neutral interval. Read by labial_simulator (LoadSpeaker);
# every key is optional (defaults in simulator/speaker.h). Values in mm, times in ms.
speaker: {id: spk_lookahead, language: fr}
strategy: look_ahead            # time_locked | look_ahead | expansionist
anticipation:
  lead_ms: 70                   # first gesture of an utterance: onset before the segment
  look_ahead_ms: 25             # onset this long before the previous constraining phone's end
  reach_fraction: 0.5           # the adapted movement is ~98 % there half-way into the segment
closure_mm: 4.0                 # LA at lip contact (marker centres on the lips)
rest: {LA: 5.0, PR: 0.0, ST: 0.0, JA: 1.5}
vowels:                         # by height: close, near-close, close-mid, mid, open-mid, near-open, open
  LA: [7.5, 8.5, 10.5, 12.0, 14.5, 17.0, 20.0]
  JA: [3.0, 4.0, 5.5, 6.5, 8.0, 10.0, 12.5]
  PR_rounded: [9.0, 8.5, 7.5, 7.0, 6.0, 5.0, 4.0]
  ST_spread: [7.0, 6.5, 5.0, 4.0, 3.0, 2.0, 1.5]   # front unrounded
  PR_unrounded: -1.0
  ST_rounded: 0.0                # before the ST-PR coupling
  ST_back_unrounded: 1.0
  rounded_LA_scale: 0.75
  nasal_LA_scale: 0.9
consonants:
  bilabial_overshoot_mm: 3.0     # virtual target below contact
  labiodental_LA: 6.0
  obstruent_JA: 2.5
  postalveolar_PR: 5.5           # rounded consonants (/S Z/)
dynamics:                        # natural frequencies of the critically damped system, 1/s
  vowel_stiffness_per_s: {LA: 34, PR: 22, ST: 25, JA: 28}
  bilabial_stiffness_per_s: 75
  labiodental_stiffness_per_s: 60
  consonant_stiffness_per_s: 40
  silence_stiffness_per_s: 14
  min_stiffness_per_s: 8
coupling: {ST_per_PR: 0.5}       # stretching falls as protrusion rises
variability:
  target_sd_mm: {LA: 0.5, PR: 0.35, ST: 0.35, JA: 0.4}
  onset_sd_ms: 8
  stiffness_sd: 0.08
  duration_jitter: 0.12          # relative sd of each phone's duration
rate: {min: 0.88, max: 1.12}     # per-item speech-rate factor
face:
  mouth_width_mm: 50
  scale: 1.0
  head_rotation_deg: 1.0
  head_translation_mm: 1.5
