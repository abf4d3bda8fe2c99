# labial -> MPEG-4 Facial Animation Parameters, FAP 2.1 text file (`labial synth --format fap`).
# Every field is described in data/faces/README.md. Each FAP is a channel in mm (terms
# gain * (P - from), `from` a speaker value from the reference set or mm) divided by its unit / 1024
# and rounded. Directions follow MPEG-4: down for lower_*, up for raise_*, away from the mouth's
# middle for stretch_*, forward for push_*. Only the lip and jaw FAPs below are set; FAP 1 (viseme)
# and 2 (expression) are never set.

# The NAME field of the header line (one word).
name: labial

# FAP units. MW and MNS are read from the speaker's marker template (`labial synth --manifest`,
# the manifest's markers.template), unless given here in mm.
fapu:
  mns_mm: ~            # mouth-nose separation (nose base 9.15 to upper lip 2.2)
  mw_mm: ~             # mouth width (corners 8.3 to 8.4)
  mouth_corners: [LC, RC]
  upper_lip: UL
  nose_base: [SN, NS, NBASE]   # the first of these the template has
  # MNS from MW when the template has no nose-base marker (~: an error then). 0.42 is a typical
  # adult ratio of the subnasale-stomion height to the mouth width (about 22 over 52 mm).
  mns_over_mw: 0.42

faps:
  3:   # open_jaw, down
    unit: MNS
    terms: [{param: JA, from: min}]
    min: 0
  4:   # lower_t_midlip: the upper lip makes 40 % of the opening above the closure
    unit: MNS
    terms: [{param: LA, from: closure, gain: -0.4}]
  5:   # raise_b_midlip, relative to the jaw: the jaw carries the lower lip down, the lip makes 60 %
    unit: MNS
    terms:
      - {param: JA, from: min}
      - {param: LA, from: closure, gain: -0.6}
  6:   # stretch_l_cornerlip: half of the stretching on each side
    unit: MW
    terms: [{param: ST, from: rest, gain: 0.5}]
  7:   # stretch_r_cornerlip
    unit: MW
    terms: [{param: ST, from: rest, gain: 0.5}]
  16:  # push_b_lip, forward
    unit: MNS
    terms: [{param: PR, from: rest}]
  17:  # push_t_lip, forward
    unit: MNS
    terms: [{param: PR, from: rest}]
  51:  # lower_t_midlip_o
    unit: MNS
    terms: [{param: LA, from: closure, gain: -0.4}]
  52:  # raise_b_midlip_o
    unit: MNS
    terms:
      - {param: JA, from: min}
      - {param: LA, from: closure, gain: -0.6}
  53:  # stretch_l_cornerlip_o
    unit: MW
    terms: [{param: ST, from: rest, gain: 0.5}]
  54:  # stretch_r_cornerlip_o
    unit: MW
    terms: [{param: ST, from: rest, gain: 0.5}]
  55:  # lower_t_lip_lm_o: the contour opens less towards the corners
    unit: MNS
    terms: [{param: LA, from: closure, gain: -0.28}]
  56:  # lower_t_lip_rm_o
    unit: MNS
    terms: [{param: LA, from: closure, gain: -0.28}]
  57:  # raise_b_lip_lm_o
    unit: MNS
    terms:
      - {param: JA, from: min, gain: 0.7}
      - {param: LA, from: closure, gain: -0.42}
  58:  # raise_b_lip_rm_o
    unit: MNS
    terms:
      - {param: JA, from: min, gain: 0.7}
      - {param: LA, from: closure, gain: -0.42}
  59:  # raise_l_cornerlip_o: the corners drop a little as the lips open
    unit: MNS
    terms: [{param: LA, from: closure, gain: -0.15}]
  60:  # raise_r_cornerlip_o
    unit: MNS
    terms: [{param: LA, from: closure, gain: -0.15}]
