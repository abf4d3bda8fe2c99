#ifndef LABIAL_FACES_GLTF_H_
#define LABIAL_FACES_GLTF_H_

// Binary glTF 2.0 (.glb, Khronos glTF 2.0 specification): a 12-byte header ("glTF", version 2,
// total length), a JSON chunk and a BIN chunk. One node with one mesh (LipMesh: POSITION, indices,
// one morph target of POSITION offsets per parameter, their names in mesh.extras.targetNames as
// Blender, three.js and Babylon.js read them) and one animation whose channel drives the node's
// "weights" from a LINEAR sampler: key times (s, from 0) and, per key, one weight per target, at
// every frame of the trajectories. Positions in metres, as glTF wants.

#include <string>

#include "core/tracks.h"
#include "faces/lip_mesh.h"

namespace labial::faces {

// The .glb bytes of `mesh` animated by `tracks` (one key per frame). `name` names the node, the
// mesh and the animation.
std::string GltfBinary(const LipMesh& mesh, const ParamTracks& tracks, const std::string& name);

}  // namespace labial::faces

#endif  // LABIAL_FACES_GLTF_H_
