# A synthetic French speaker of Öhman's kind (Öhman 1966, 1967; simulator/ohman.h): each labial
# parameter follows a vowel-to-vowel movement on which the consonants' gestures are superimposed
# through a coarticulation function, s = v + k(t) w_c (c - v), then damped by a critically damped
# second-order system. Look-ahead rounding: the movement towards the next vowel starts as soon as
# the last phone constraining the parameter ends. Lip markers on the inner lip contour that meet
# at closure (LA = 0 at contact). Every key is optional (simulator/speaker.h). mm, ms.
speaker: {id: spk_ohman, language: fr}
model: ohman                    # ta | ohman | gestural (labial simulate --model overrides it)
strategy: look_ahead            # time_locked | look_ahead | expansionist (--strategy)
anticipation:
  lead_ms: 80                   # time-locked: the vowel movement starts this long before V2
  look_ahead_ms: 20             # look-ahead: this long before the last constraining phone ends
  reach_fraction: 0.45          # the vowel movement arrives this far into the next vowel
closure_mm: 4.0                 # the lip gaps below are written for markers 4 mm apart ...
lip_markers:
  distance_at_closure_mm: 0.0   # ... and moved to inner-lip markers that meet (--closure-mm)
rest: {LA: 5.5, PR: 0.0, ST: 0.0, JA: 1.5}
vowels:
  LA: [7.0, 8.5, 10.5, 12.5, 15.0, 17.5, 20.5]
  JA: [3.0, 4.0, 5.0, 6.5, 8.0, 10.5, 13.0]
  PR_rounded: [9.5, 9.0, 8.0, 7.0, 6.0, 5.0, 4.0]
  ST_spread: [7.5, 6.5, 5.5, 4.5, 3.0, 2.0, 1.5]
  PR_unrounded: -1.0
  ST_rounded: 0.0
  ST_back_unrounded: 1.0
  rounded_LA_scale: 0.7
  nasal_LA_scale: 0.9
consonants:
  bilabial_overshoot_mm: 6.0    # c for LA: a virtual target below contact
  labiodental_LA: 6.0
  obstruent_JA: 2.5
  postalveolar_PR: 6.0
dynamics:                       # the consonants' and vowels' own stiffness: unused by ohman
  vowel_stiffness_per_s: {LA: 34, PR: 22, ST: 25, JA: 28}
ohman:
  coarticulation: {LA: 1.0, PR: 0.85, ST: 0.8, JA: 0.6}   # w_c where a consonant binds
  consonant_rise_ms: 75         # k(t): 0 -> 1 before the consonant
  consonant_fall_ms: 60         # k(t): 1 -> 0 after it
  damping_per_s: {LA: 60, PR: 28, ST: 30, JA: 36}          # second-order damping of s
coupling: {ST_per_PR: 0.5}
variability:
  target_sd_mm: {LA: 0.5, PR: 0.35, ST: 0.35, JA: 0.4}
  onset_sd_ms: 8
  stiffness_sd: 0.08            # relative: k(t) rise and fall, damping
  duration_jitter: 0.12
rate: {min: 0.88, max: 1.12}
face:
  mouth_width_mm: 51
  scale: 1.02
  head_rotation_deg: 1.0
  head_translation_mm: 1.5
