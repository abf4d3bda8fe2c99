# labial -> ARKit blendshape weights, written as a Live Link Face CSV (`labial synth --format arkit`).
# Every field is described in data/faces/README.md. A channel's value is the sum of its terms plus
# `offset`, clamped to [min, max]; a term is gain * (P - from) / (to - from). `from` and `to` name the
# speaker's values taken from the reference set (min, max, rest, closure; `rest+2` adds 2 mm) or give
# mm. Blendshapes not listed here are written as 0.

# Frames per second of the Timecode's FF field (Live Link Face records ARKit at 60 fps).
timecode_fps: 60

blendshapes:
  # The jaw: 0 at the speaker's most closed jaw, 1 at the most open.
  JawOpen:
    terms: [{param: JA, from: min, to: max}]
    min: 0
    max: 1
  # Closed lips over an open jaw (ARKit's mouthClose moves with jawOpen): the jaw's opening minus
  # the lips' opening above the closure, so that a bilabial closure with the jaw open has
  # MouthClose = JawOpen.
  MouthClose:
    terms:
      - {param: JA, from: min, to: max}
      - {param: LA, from: closure, to: max, gain: -1}
    min: 0
    max: 1
  # Protrusion beyond rest: pucker with narrow lips, funnel with open lips.
  MouthPucker:
    terms:
      - {param: PR, from: rest, to: max}
      - {param: LA, from: closure, to: max, gain: -0.5}
    min: 0
    max: 1
  MouthFunnel:
    terms:
      - {param: PR, from: rest, to: max, gain: 0.8}
      - {param: LA, from: closure, to: max, gain: 0.4}
    offset: -0.2
    min: 0
    max: 1
  # Stretching beyond rest, both corners alike.
  MouthStretchLeft:
    terms: [{param: ST, from: rest, to: max}]
    min: 0
    max: 1
  MouthStretchRight:
    terms: [{param: ST, from: rest, to: max}]
    min: 0
    max: 1
  # Lips pressed tighter than the speaker's usual closure roll in.
  MouthRollLower:
    terms: [{param: LA, from: closure, to: min}]
    min: 0
    max: 1
  MouthRollUpper:
    terms: [{param: LA, from: closure, to: min, gain: 0.7}]
    min: 0
    max: 1
  # Lips opened further than the jaw opens them: 60 % by the lower lip, 40 % by the upper.
  MouthLowerDownLeft:
    terms:
      - {param: LA, from: closure, to: max, gain: 0.6}
      - {param: JA, from: min, to: max, gain: -0.6}
    min: 0
    max: 1
  MouthLowerDownRight:
    terms:
      - {param: LA, from: closure, to: max, gain: 0.6}
      - {param: JA, from: min, to: max, gain: -0.6}
    min: 0
    max: 1
  MouthUpperUpLeft:
    terms:
      - {param: LA, from: closure, to: max, gain: 0.4}
      - {param: JA, from: min, to: max, gain: -0.4}
    min: 0
    max: 1
  MouthUpperUpRight:
    terms:
      - {param: LA, from: closure, to: max, gain: 0.4}
      - {param: JA, from: min, to: max, gain: -0.4}
    min: 0
    max: 1
