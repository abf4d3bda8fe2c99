#ifndef LABIAL_FACES_LIP_MESH_H_
#define LABIAL_FACES_LIP_MESH_H_

// A small lip-and-jaw mesh driven by the four parameters, for the glTF export and the report's
// stills. Three rings of GltfMap::contour_points vertices around the mouth: the inner lip contour,
// the outer (vermilion) contour and a skin ring (chin below, philtrum above), in the head frame of
// labial (x towards the speaker's left, y up, z forward, mm; glTF's +Y up, +Z forward).
//
// The geometry is affine in each parameter with no cross terms, so that one morph target per
// parameter reproduces it exactly: the inner aperture is LA minus the speaker's closure (60 % of it
// below the contact line), the corners move out by half of ST, PR moves the lips forward (the
// middle more than the corners), and JA moves the chin ring down and a little back. The lips do
// not follow JA: LA is the lip aperture itself.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "faces/face_map.h"

namespace labial::faces {

struct LipMesh {
  std::vector<Eigen::Vector3d> base;  // mm: the shape with every target's parameter at its `from`
  std::vector<std::array<std::uint32_t, 3>> triangles;  // counter-clockwise seen from +z
  std::vector<int> vertex_ring;                         // 0 inner, 1 outer, 2 skin: per vertex
  struct Target {
    std::string name;
    int param = 0;                         // LabialParam
    double from_mm = 0.0, to_mm = 0.0;     // weight 0 and 1
    double rest_weight = 0.0;              // the weight of the speaker's rest (a NaN parameter)
    std::vector<Eigen::Vector3d> offsets;  // mm per vertex at weight 1
  };
  std::vector<Target> targets;

  std::size_t num_vertices() const { return base.size(); }
  // Each target's weight for one frame of the parameters (mm): (p - from) / (to - from); the rest's
  // weight for a parameter that is NaN (not available).
  std::vector<double> Weights(const double* params) const;
  // The vertices for a set of weights (one per target).
  std::vector<Eigen::Vector3d> Pose(const std::vector<double>& weights) const;
};

// Throws DataError (naming the mapping entry) when a target's `from` and `to` coincide for this
// speaker.
LipMesh BuildLipMesh(const GltfMap& map, const SpeakerValues& speaker);

// The mesh's vertices for absolute parameter values (mm), straight from the geometry (the
// reference the morph targets must reproduce).
std::vector<Eigen::Vector3d> LipMeshGeometry(const GltfMap& map, const SpeakerValues& speaker,
                                             const std::array<double, kNumLabialParams>& params);

}  // namespace labial::faces

#endif  // LABIAL_FACES_LIP_MESH_H_
