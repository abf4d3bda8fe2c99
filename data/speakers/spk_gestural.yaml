# A synthetic French speaker driven by a gestural score in the manner of task dynamics
# (Saltzman & Munhall 1989; Browman & Goldstein 1992; simulator/gestural.h): overlapping
# gestures with activation intervals on the tract variables lip gap, protrusion, stretching and
# jaw; blended critically damped targets (consonant constrictions stronger than vowels); a
# neutral attractor; bilabial closures aiming at a virtual gap below contact, stopped by the
# lips; jaw and lips as one coordinative structure. Every key is optional (simulator/speaker.h).
speaker: {id: spk_gestural, language: fr}
model: gestural                 # ta | ohman | gestural (labial simulate --model overrides it)
strategy: look_ahead            # vowel gestures' onsets (--strategy)
anticipation:
  lead_ms: 75
  look_ahead_ms: 25
closure_mm: 4.0                 # LA at lip contact (marker centres on the lips)
rest: {LA: 5.0, PR: 0.0, ST: 0.0, JA: 1.5}
vowels:
  LA: [7.5, 8.5, 10.0, 12.0, 14.5, 16.5, 19.5]
  JA: [3.0, 4.0, 5.5, 6.5, 8.0, 10.0, 12.0]
  PR_rounded: [8.5, 8.0, 7.5, 7.0, 6.0, 5.0, 4.0]
  ST_spread: [7.0, 6.5, 5.0, 4.0, 3.0, 2.0, 1.5]
  PR_unrounded: -1.0
  ST_rounded: 0.0
  ST_back_unrounded: 1.0
  rounded_LA_scale: 0.75
  nasal_LA_scale: 0.9
consonants:
  bilabial_overshoot_mm: 3.0    # the virtual closure target: 3 mm beyond contact
  labiodental_LA: 6.0
  obstruent_JA: 2.5
  postalveolar_PR: 5.5
dynamics:                       # the gestures' natural frequencies, 1/s
  vowel_stiffness_per_s: {LA: 30, PR: 24, ST: 24, JA: 26}
  bilabial_stiffness_per_s: 80
  labiodental_stiffness_per_s: 60
  consonant_stiffness_per_s: 45
gestural:
  vowel_strength: 1.0           # blending strengths
  consonant_strength: 8.0
  activation_ramp_ms: 30        # activation rises and falls over this
  release_ms: 30                # vowel gestures stay active this long after their segment
  consonant_lead_ms: 60         # consonant gestures activate this long before their segment
  neutral_stiffness_per_s: 12   # the neutral attractor
  jaw_lip_ratio: 0.7            # lip gap per mm of jaw opening
  jaw_weight: 3.0               # the jaw is heavier than the lips
  contact_stiffness_per_s: 400  # lip tissue at contact
coupling: {ST_per_PR: 0.5}
variability:
  target_sd_mm: {LA: 0.5, PR: 0.35, ST: 0.35, JA: 0.4}
  onset_sd_ms: 8
  stiffness_sd: 0.08
  duration_jitter: 0.12
rate: {min: 0.88, max: 1.12}
face:
  mouth_width_mm: 49
  scale: 0.99
  head_rotation_deg: 1.0
  head_translation_mm: 1.5
