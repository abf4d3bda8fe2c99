# Imports a .glb with Blender's bundled glTF importer and writes what it made of the morph-target
# animation as JSON: per mesh with shape keys, their names and each F-curve's keyframes.
#   blender --background --factory-startup --python blender_import.py -- IN.glb OUT.json
import json
import sys

import numpy

# Debian 12's Blender 3.4 importer still uses numpy.bool, which numpy 1.24 removed.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

import bpy

glb, out = sys.argv[sys.argv.index("--") + 1:]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=glb)
scene = bpy.context.scene
result = {"fps": scene.render.fps / scene.render.fps_base, "meshes": []}
for obj in bpy.data.objects:
    if obj.type != "MESH" or obj.data.shape_keys is None:
        continue
    keys = obj.data.shape_keys
    curves = {}
    action = keys.animation_data.action if keys.animation_data else None
    if action is not None:
        for fcurve in action.fcurves:
            curves[fcurve.data_path] = [[p.co[0], p.co[1]] for p in fcurve.keyframe_points]
    result["meshes"].append({
        "name": obj.name,
        "vertices": len(obj.data.vertices),
        "polygons": len(obj.data.polygons),
        "shape_keys": [block.name for block in keys.key_blocks],
        "action": action.name if action is not None else "",
        "curves": curves,
    })
with open(out, "w") as f:
    json.dump(result, f)
