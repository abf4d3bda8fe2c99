# labial -> Rhubarb Lip Sync mouth cues (`labial synth --format rhubarb --out cues.json|cues.tsv`).
# Every field is described in data/faces/README.md. Each phone gets one shape: first the phone
# rules (by articulatory features of the inventory), then pauses, then the trajectories at the
# phone's centre through `shapes`; consecutive equal shapes are merged into one cue.

# Phones that decide their shape, first match wins (FeatureQuery syntax, core/phonetics/inventory.h).
phones:
  - {shape: A, features: "place=bilabial"}      # closed lips: p b m
  - {shape: G, features: "place=labiodental"}   # upper teeth on the lower lip: f v
  - {shape: H, features: "manner=lateral"}      # tongue behind the upper teeth: l

# Pauses at least this long are the rest shape; shorter ones are decided from the trajectories.
pause: {shape: X, min_duration_s: 0.15}

# 0 closed .. 1 wide open, and 0 neutral .. 1 fully protruded.
openness:
  terms: [{param: LA, from: closure, to: max}]
  min: 0
  max: 1
rounding:
  terms: [{param: PR, from: rest, to: max}]
  min: 0
  max: 1

# First match wins; a bound that is not given does not apply.
shapes:
  - {shape: A, openness_max: 0.04}                     # lips closed by the trajectories
  - {shape: F, rounding_min: 0.5, openness_max: 0.35}  # puckered: u o w
  - {shape: E, rounding_min: 0.35}                     # slightly rounded: O, 9
  - {shape: D, openness_min: 0.6}                      # wide open: a
  - {shape: C, openness_min: 0.3}                      # open: E, e
default_shape: B                                       # slightly open, most consonants
