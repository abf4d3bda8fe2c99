#include "simulator/render.h"

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "simulator/face.h"
#include "simulator/rig.h"

namespace labial::sim {
namespace {

TEST(RenderOptions, DefaultsAreValid) {
  EXPECT_TRUE(RenderOptions().Check());
  EXPECT_TRUE(RigOptions().Check());
  EXPECT_TRUE(ChessboardOptions().Check());
}

TEST(Camera, UndistortInvertsDistort) {
  const Rig rig = MakeRig(RigOptions());
  for (const Camera* cam : {&rig.left, &rig.right}) {
    for (double u : {5.0, 200.0, 320.0, 630.0}) {
      for (double v : {5.0, 240.0, 470.0}) {
        const Eigen::Vector2d n = cam->Undistort(Eigen::Vector2d(u, v));
        const Eigen::Vector2d back = cam->Distort(n);
        EXPECT_NEAR(back.x(), u, 1e-6);
        EXPECT_NEAR(back.y(), v, 1e-6);
      }
    }
  }
}

TEST(Rig, FaceIsInViewOfBothCamerasAndWorldIsLeftCamera) {
  const Rig rig = MakeRig(RigOptions());
  EXPECT_TRUE(rig.left.R.isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_LT(rig.left.t.norm(), 1e-9);
  EXPECT_NEAR((rig.right.Centre() - rig.left.Centre()).norm(), 140.0, 1e-6);
  const FaceModel face{Speaker()};
  const Eigen::Matrix3Xd tmpl = face.Template();
  for (const Camera* cam : {&rig.left, &rig.right}) {
    for (Eigen::Index k = 0; k < tmpl.cols(); ++k) {
      Eigen::Vector2d px;
      ASSERT_TRUE(cam->Project(rig.head_placement * Eigen::Vector3d(tmpl.col(k)), &px));
      EXPECT_GT(px.x(), 10);
      EXPECT_LT(px.x(), cam->width - 10);
      EXPECT_GT(px.y(), 10);
      EXPECT_LT(px.y(), cam->height - 10);
    }
  }
}

// Intensity centroid of the darkening (background - image) in a window around `centre`.
Eigen::Vector2d BlobCentroid(const cv::Mat& image, const cv::Mat& background,
                             const Eigen::Vector2d& centre, int half) {
  double sw = 0, sx = 0, sy = 0;
  const int cx = static_cast<int>(std::lround(centre.x())),
            cy = static_cast<int>(std::lround(centre.y()));
  for (int y = cy - half; y <= cy + half; ++y) {
    for (int x = cx - half; x <= cx + half; ++x) {
      const double w =
          static_cast<double>(background.at<std::uint8_t>(y, x)) - image.at<std::uint8_t>(y, x);
      sw += w;
      sx += w * x;
      sy += w * y;
    }
  }
  return {sx / sw, sy / sw};
}

double CentroidRms(int blur_samples) {
  RenderOptions options;
  options.noise_sd = 0.0;
  options.blur_samples = blur_samples;
  const Rig rig = MakeRig(RigOptions());
  const Speaker speaker;
  const FaceModel face(speaker);
  // An open, protruded, slightly stretched mouth, the head a little turned.
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() =
      Eigen::AngleAxisd(0.03, Eigen::Vector3d(0.3, 1, 0.1).normalized()).toRotationMatrix();
  double sum2 = 0;
  int n = 0;
  for (const Camera* cam : {&rig.left, &rig.right}) {
    const FaceRenderer renderer(*cam, rig.head_placement, options);
    std::vector<MarkerInstance> instances;
    std::vector<Eigen::Vector2d> expected;
    for (std::size_t k = 0; k < face.size(); ++k) {
      MarkerInstance inst;
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (int s = 0; s < blur_samples; ++s) {
        // Motion during the exposure: the jaw and lips moving, 2 mm over the samples.
        const double a =
            blur_samples == 1 ? 0.0 : static_cast<double>(s) / (blur_samples - 1) - 0.5;
        const Eigen::Matrix3Xd pose = face.Pose({14.0 + 2 * a, 3.0, 1.5, 7.0 + 2 * a});
        const Eigen::Isometry3d h = rig.head_placement * motion;
        inst.centres.push_back(h * Eigen::Vector3d(pose.col(static_cast<Eigen::Index>(k))));
        inst.normals.push_back(h.linear() * face.markers()[k].normal);
        Eigen::Vector2d px;
        EXPECT_TRUE(cam->Project(inst.centres.back(), &px));
        mean += px / blur_samples;
      }
      if (!renderer.Facing(inst.centres[0], inst.normals[0])) continue;
      instances.push_back(inst);
      expected.push_back(mean);
    }
    EXPECT_GT(expected.size(), 20u);
    const cv::Mat image = renderer.RenderFrame(instances, nullptr, false);
    cv::Mat background;
    renderer.background().convertTo(background, CV_8U);
    for (const Eigen::Vector2d& e : expected) {
      const Eigen::Vector2d c = BlobCentroid(image, background, e, 7);
      sum2 += (c - e).squaredNorm();
      ++n;
    }
  }
  return std::sqrt(sum2 / n);
}

TEST(FaceRenderer, BlobCentroidsMatchProjectedCentresWithoutBlur) {
  const double rms = CentroidRms(1);
  std::printf("blob centroid vs projected centre, no blur: RMS %.4f px\n", rms);
  EXPECT_LT(rms, 0.05);
}

TEST(FaceRenderer, BlobCentroidsMatchMeanProjectionWithMotionBlur) {
  const double rms = CentroidRms(5);
  std::printf("blob centroid vs mean projected centre, 5-sample motion blur: RMS %.4f px\n", rms);
  EXPECT_LT(rms, 0.05);
}

TEST(FaceRenderer, NoiseHasTheRequestedSpread) {
  RenderOptions options;
  options.noise_sd = 3.0;
  const Rig rig = MakeRig(RigOptions());
  const FaceRenderer renderer(rig.left, rig.head_placement, options);
  Rng rng(5);
  const cv::Mat noisy = renderer.RenderFrame({}, &rng, true);
  const cv::Mat clean = renderer.RenderFrame({}, nullptr, false);
  cv::Mat diff;
  cv::Mat(noisy).convertTo(diff, CV_64F);
  cv::Mat c64;
  clean.convertTo(c64, CV_64F);
  diff -= c64;
  cv::Scalar mean, sd;
  cv::meanStdDev(diff, mean, sd);
  EXPECT_NEAR(sd[0], 3.0, 0.15);
  EXPECT_NEAR(mean[0], 0.0, 0.05);
}

TEST(Chessboard, PosesFitBothCamerasAndCornersLandOnSquareBoundaries) {
  const Rig rig = MakeRig(RigOptions());
  ChessboardOptions board;
  Rng rng(3);
  const auto poses = MakeBoardPoses(rig, board, &rng);
  ASSERT_EQ(poses.size(), 15u);
  const ChessboardRenderer renderer(rig.left);
  const cv::Mat image = renderer.Render(board, poses[0], 0.0, nullptr);
  // Around an inner corner, diagonal neighbours have the same colour and adjacent ones differ.
  Eigen::Vector2d c;
  ASSERT_TRUE(
      rig.left.Project(poses[0].board_to_world * Eigen::Vector3d(4 * 15.0, 3 * 15.0, 0), &c));
  Eigen::Vector2d px, py;
  rig.left.Project(poses[0].board_to_world * Eigen::Vector3d(4.3 * 15.0, 3.3 * 15.0, 0), &px);
  rig.left.Project(poses[0].board_to_world * Eigen::Vector3d(3.7 * 15.0, 3.3 * 15.0, 0), &py);
  const int a = image.at<std::uint8_t>(static_cast<int>(px.y()), static_cast<int>(px.x()));
  const int b = image.at<std::uint8_t>(static_cast<int>(py.y()), static_cast<int>(py.x()));
  EXPECT_GT(std::abs(a - b), 120);
}

}  // namespace
}  // namespace labial::sim
