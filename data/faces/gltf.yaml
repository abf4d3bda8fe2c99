# labial -> binary glTF 2.0 (.glb): a small lip-and-jaw mesh with one morph target per parameter
# and its weights animation at the synthesis rate (`labial synth --format gltf --out lips.glb`).
# Every field is described in data/faces/README.md.

# The neutral mouth of the mesh, mm (the mesh is written in metres, as glTF wants).
mesh:
  mouth_width_mm: 50
  upper_lip_height_mm: 8
  lower_lip_height_mm: 10
  chin_height_mm: 30
  contour_points: 24

# One morph target per parameter: weight 0 at `from`, 1 at `to` (speaker values from the reference
# set, or mm). The mesh's base shape has every parameter at its `from`; the target moves the mesh by
# the parameter's change from `from` to `to`.
targets:
  LA: {param: LA, from: min, to: max}
  PR: {param: PR, from: min, to: max}
  ST: {param: ST, from: min, to: max}
  JA: {param: JA, from: min, to: max}
