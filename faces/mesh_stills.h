#ifndef LABIAL_FACES_MESH_STILLS_H_
#define LABIAL_FACES_MESH_STILLS_H_

// Still frames of the lip mesh drawn with OpenCV (flat-shaded triangles, back to front, the mouth
// opening dark): a front view above a profile view per pose, the poses side by side, as one PNG.

#include <filesystem>
#include <string>
#include <vector>

#include "faces/lip_mesh.h"

namespace labial::faces {

struct MeshPose {
  std::string label;            // "t = 0.42 s: closure"
  std::vector<double> weights;  // one per target of the mesh
};

// Writes the stills (atomically). Throws DataError naming `path` when it cannot be written.
void WriteMeshStills(const std::filesystem::path& path, const LipMesh& mesh,
                     const std::vector<MeshPose>& poses);

}  // namespace labial::faces

#endif  // LABIAL_FACES_MESH_STILLS_H_
