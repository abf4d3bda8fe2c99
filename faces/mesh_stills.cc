#include "faces/mesh_stills.h"

#include <algorithm>
#include <numeric>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace labial::faces {
namespace {

constexpr int kPanel = 320;     // pixels per view, square
constexpr double kScale = 3.2;  // pixels per mm
constexpr int kLabelHeight = 28;

// Draws one view of the posed mesh: `u` and `v` pick the horizontal and vertical axes (0 x, 1 y,
// 2 z), `depth` the axis towards the viewer.
void DrawView(cv::Mat& canvas, const cv::Point2d& centre, const LipMesh& mesh,
              const std::vector<Eigen::Vector3d>& vertices, int u, int v, int depth,
              double u_sign) {
  const auto project = [&](const Eigen::Vector3d& p) {
    return cv::Point(static_cast<int>(std::lround(centre.x + u_sign * p[u] * kScale)),
                     static_cast<int>(std::lround(centre.y - p[v] * kScale)));
  };
  // The mouth opening, behind everything.
  const std::size_t n = vertices.size() / 3;
  if (depth == 2) {
    std::vector<cv::Point> opening;
    for (std::size_t i = 0; i < n; ++i) opening.push_back(project(vertices[i]));
    cv::fillPoly(canvas, std::vector<std::vector<cv::Point>>{opening}, cv::Scalar(40, 30, 60),
                 cv::LINE_AA);
  }
  std::vector<std::size_t> order(mesh.triangles.size());
  std::iota(order.begin(), order.end(), 0);
  const auto mean_depth = [&](std::size_t t) {
    const auto& tri = mesh.triangles[t];
    return vertices[tri[0]][depth] + vertices[tri[1]][depth] + vertices[tri[2]][depth];
  };
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return mean_depth(a) < mean_depth(b); });
  const Eigen::Vector3d light = Eigen::Vector3d(0.3, 0.5, 1.0).normalized();
  for (std::size_t t : order) {
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3d normal =
        (vertices[tri[1]] - vertices[tri[0]]).cross(vertices[tri[2]] - vertices[tri[0]]);
    const double norm = normal.norm();
    const double shade = norm > 1e-12 ? 0.35 + 0.65 * std::abs(normal.dot(light)) / norm : 0.35;
    // Lips (inner-outer band) red, skin (outer-skin band) beige; BGR.
    const bool lip = mesh.vertex_ring[tri[0]] == 0 || mesh.vertex_ring[tri[1]] == 0 ||
                     mesh.vertex_ring[tri[2]] == 0;
    const cv::Scalar base = lip ? cv::Scalar(80, 80, 190) : cv::Scalar(150, 185, 225);
    std::vector<cv::Point> points = {project(vertices[tri[0]]), project(vertices[tri[1]]),
                                     project(vertices[tri[2]])};
    cv::fillConvexPoly(canvas, points, base * shade, cv::LINE_AA);
  }
}

}  // namespace

void WriteMeshStills(const std::filesystem::path& path, const LipMesh& mesh,
                     const std::vector<MeshPose>& poses) {
  const int columns = std::max<int>(1, static_cast<int>(poses.size()));
  cv::Mat canvas(2 * kPanel + kLabelHeight, columns * kPanel, CV_8UC3, cv::Scalar(255, 255, 255));
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const std::vector<Eigen::Vector3d> vertices = mesh.Pose(poses[k].weights);
    const double x0 = static_cast<double>(k) * kPanel;
    // Front view (x to the viewer's right is the speaker's left), profile seen from the speaker's
    // left.
    DrawView(canvas, {x0 + 0.5 * kPanel, kLabelHeight + 0.45 * kPanel}, mesh, vertices, 0, 1, 2,
             1.0);
    DrawView(canvas, {x0 + 0.55 * kPanel, kLabelHeight + 1.45 * kPanel}, mesh, vertices, 2, 1, 0,
             -1.0);
    cv::putText(canvas, poses[k].label, {static_cast<int>(x0) + 8, 20}, cv::FONT_HERSHEY_SIMPLEX,
                0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    if (k > 0) {
      cv::line(canvas, {static_cast<int>(x0), 0}, {static_cast<int>(x0), canvas.rows},
               cv::Scalar(200, 200, 200));
    }
  }
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", canvas, png)) throw DataError(path, "", "PNG encoding failed");
  WriteFileAtomically(path,
                      std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace labial::faces
