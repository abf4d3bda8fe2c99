# A valid corpus manifest (schema: MANIFEST.md). Check it with:  labial manifest check example.yaml
# The items are already-measured marker tracks (TRC) with Praat TextGrid phone tiers; a stereo
# recording would instead give {left: rec/<id>/left/%05d.png, right: rec/<id>/right/%05d.png}
# and needs a rig (see MANIFEST.md).
labial_manifest: 1
speaker: {id: example01, language: fr}
rate_hz: 120
markers:
  template:                              # mean positions in the head frame, mm
    - {name: UL, position: [0, 12, 8]}   # upper lip
    - {name: LL, position: [0, -12, 8]}  # lower lip
    - {name: LC, position: [-25, 0, 0]}  # left lip corner
    - {name: RC, position: [25, 0, 0]}   # right lip corner
    - {name: CH, position: [0, -45, 0]}  # chin
    - {name: NT, position: [0, 35, 22]}  # nose tip
    - {name: F1, position: [-30, 85, 0]} # forehead
    - {name: F2, position: [30, 85, 0]}
    - {name: F3, position: [0, 95, 5]}
  rigid: [NT, F1, F2, F3]                # head-motion reference
  params:
    LA: {distance: [UL, LL]}             # lip aperture: absolute distance, closure is 0
    PR: {mean_of: [UL, LL], axis: z}     # protrusion: deviation of the mean lip position along z
    ST: {distance: [LC, RC], deviation: true}
    JA: {mean_of: [CH], axis: -y}        # jaw aperture: the chin going down
items:
  - id: vowel_a
    category: vowel
    split: train
    recording: {tracks: example/rec/vowel_a.trc}
    annotation: {file: example/ann/vowel_a.TextGrid, tier: phones}
  - id: cv_pa
    category: cv
    split: train
    recording: {tracks: example/rec/cv_pa.trc}
    annotation: {file: example/ann/cv_pa.TextGrid, tier: phones}
  - id: vcv_apa
    category: vcv
    split: train
    recording: {tracks: {file: example/rec/vcv_apa.trc, sha256: 2a0331c3faa09605f2de6112277420dec73242e5b43ad73d60cae04ffd60a75c}}
    annotation: {file: example/ann/vcv_apa.TextGrid, tier: phones}
  - id: sent_01
    category: sentence
    split: test
    recording: {tracks: example/rec/sent_01.trc}
    annotation: {file: example/ann/sent_01.TextGrid, tier: phones}
    text: "bas"
