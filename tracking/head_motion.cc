#include "tracking/head_motion.h"

#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/io/fingerprint.h"
#include "tracking/rigid.h"

namespace labial {

bool HeadMotionOptions::Check() const { return iterations >= 1 && min_rigid_markers >= 3; }

std::string HeadMotionSummary::BriefReport() const {
  std::ostringstream out;
  out << frames_aligned << " frames aligned, " << frames_without_pose
      << " without a head pose; rigid residual rms " << rigid_rms_mm << " mm, max " << rigid_max_mm
      << " mm";
  return out.str();
}

std::map<std::string, std::string> HeadMotionOptions::ToMap() const {
  return {{"iterations", OptionValue(iterations)},
          {"min_rigid_markers", OptionValue(min_rigid_markers)}};
}

MarkerTracks RemoveHeadMotion(const MarkerTracks& world, const std::vector<std::string>& rigid,
                              const std::vector<Eigen::Vector3d>& reference,
                              const HeadMotionOptions& options, HeadMotionSummary* summary) {
  if (!options.Check()) throw UsageError("RemoveHeadMotion: invalid HeadMotionOptions");
  if (static_cast<int>(rigid.size()) < 3) {
    throw DataError("head motion: at least 3 rigid markers are needed, got " +
                    std::to_string(rigid.size()));
  }
  if (!reference.empty() && reference.size() != rigid.size()) {
    throw UsageError("RemoveHeadMotion: one reference position per rigid marker");
  }
  std::vector<int> index;
  for (const std::string& name : rigid) {
    const int i = world.MarkerIndex(name);
    if (i < 0) throw DataError("head motion: rigid marker '" + name + "' is not tracked");
    index.push_back(i);
  }
  const int frames = static_cast<int>(world.num_frames());
  const int r = static_cast<int>(index.size());
  auto rigid_points = [&](int f, std::vector<int>* which) {
    which->clear();
    for (int k = 0; k < r; ++k) {
      if (std::isfinite(world.positions(f, 3 * index[k]))) which->push_back(k);
    }
  };
  // Initial mean: the first frame with every rigid marker.
  Eigen::Matrix3Xd mean(3, r);
  bool have_mean = false;
  std::vector<int> which;
  for (int f = 0; f < frames && !have_mean; ++f) {
    rigid_points(f, &which);
    if (static_cast<int>(which.size()) == r) {
      for (int k = 0; k < r; ++k) mean.col(k) = world.Position(f, index[k]);
      have_mean = true;
    }
  }
  if (!have_mean) throw DataError("head motion: no frame shows every rigid marker");
  if (!reference.empty()) {
    Eigen::Matrix3Xd ref(3, r);
    for (int k = 0; k < r; ++k) ref.col(k) = reference[k];
    Eigen::Isometry3d to_ref;
    if (RigidAlign(mean, ref, &to_ref)) mean = to_ref * mean;
  }
  std::vector<Eigen::Isometry3d> pose(frames, Eigen::Isometry3d::Identity());
  std::vector<char> has_pose(frames, 0);
  auto align_all = [&]() {
    for (int f = 0; f < frames; ++f) {
      rigid_points(f, &which);
      has_pose[f] = 0;
      if (static_cast<int>(which.size()) < options.min_rigid_markers) continue;
      Eigen::Matrix3Xd from(3, which.size()), to(3, which.size());
      for (std::size_t q = 0; q < which.size(); ++q) {
        from.col(q) = world.Position(f, index[which[q]]);
        to.col(q) = mean.col(which[q]);
      }
      has_pose[f] = RigidAlign(from, to, &pose[f]) ? 1 : 0;
    }
  };
  for (int it = 0; it < options.iterations; ++it) {
    align_all();
    Eigen::Matrix3Xd sum = Eigen::Matrix3Xd::Zero(3, r);
    Eigen::VectorXd count = Eigen::VectorXd::Zero(r);
    for (int f = 0; f < frames; ++f) {
      if (!has_pose[f]) continue;
      for (int k = 0; k < r; ++k) {
        if (!std::isfinite(world.positions(f, 3 * index[k]))) continue;
        sum.col(k) += pose[f] * world.Position(f, index[k]);
        count[k] += 1;
      }
    }
    Eigen::Matrix3Xd next = mean;
    for (int k = 0; k < r; ++k) {
      if (count[k] > 0) next.col(k) = sum.col(k) / count[k];
    }
    // Keep the frame fixed: re-anchor the new mean to the previous one (or the reference).
    Eigen::Isometry3d anchor;
    if (RigidAlign(next, mean, &anchor)) next = anchor * next;
    mean = next;
  }
  align_all();

  MarkerTracks head = world;
  head.frame = MarkerFrame::kHead;
  HeadMotionSummary local;
  HeadMotionSummary* s = summary != nullptr ? summary : &local;
  *s = HeadMotionSummary();
  double sum2 = 0;
  long count = 0;
  for (int f = 0; f < frames; ++f) {
    if (!has_pose[f]) {
      head.positions.row(f).setConstant(kGap);
      ++s->frames_without_pose;
      continue;
    }
    ++s->frames_aligned;
    for (std::size_t mk = 0; mk < world.num_markers(); ++mk) {
      if (!std::isfinite(world.positions(f, 3 * mk))) continue;
      head.positions.block<1, 3>(f, 3 * mk) = (pose[f] * world.Position(f, mk)).transpose();
    }
    for (int k = 0; k < r; ++k) {
      if (!std::isfinite(world.positions(f, 3 * index[k]))) continue;
      const double e = (head.Position(f, index[k]) - mean.col(k)).norm();
      sum2 += e * e;
      ++count;
      s->rigid_max_mm = std::max(s->rigid_max_mm, e);
    }
  }
  s->rigid_rms_mm = count > 0 ? std::sqrt(sum2 / count) : 0.0;
  return head;
}

}  // namespace labial
