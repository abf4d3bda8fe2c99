#include "simulator/figures.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "plot/plot.h"

namespace labial::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Frames whose time lies in [t0, t1].
std::pair<Eigen::Index, Eigen::Index> FrameRange(const ParamTracks& p, double t0, double t1) {
  const auto n = static_cast<Eigen::Index>(p.num_frames());
  auto f0 = static_cast<Eigen::Index>(std::ceil((t0 - p.start_s) * p.rate_hz - 1e-9));
  auto f1 = static_cast<Eigen::Index>(std::floor((t1 - p.start_s) * p.rate_hz + 1e-9));
  f0 = std::clamp<Eigen::Index>(f0, 0, n - 1);
  f1 = std::clamp<Eigen::Index>(f1, 0, n - 1);
  return {f0, f1};
}

bool Contains(const std::vector<std::string>& set, const std::string& s) {
  return std::find(set.begin(), set.end(), s) != set.end();
}

}  // namespace

void WriteTruthFigure(const std::filesystem::path& png, const std::string& title,
                      const ParamTracks& params, const std::vector<TimedPhone>& phones,
                      const Speaker& speaker) {
  std::vector<plot::PhoneMark> marks;
  for (const TimedPhone& p : phones) marks.push_back({p.start_s, p.end_s, p.pause ? "" : p.symbol});
  plot::Figure fig = plot::ParamFigure(
      title, {{"ground truth", params.rate_hz, params.start_s, params.values, false}}, marks);
  if (!fig.panels.empty()) {
    fig.panels[0].hlines.push_back({speaker.closure_mm, "closure", std::nullopt, true});
  }
  if (fig.panels.size() > 1) {
    fig.panels[1].hlines.push_back(
        {speaker.rounded_pr_mm[0], "close rounded target", std::nullopt, true});
  }
  plot::WritePng(png, fig, 1400, 1000);
}

double ProtrusionRiseOnset(const ParamTracks& params, const std::vector<TimedPhone>& phones) {
  // The first and last non-pause phones are the two vowels.
  int first = -1, last = -1;
  for (int i = 0; i < static_cast<int>(phones.size()); ++i) {
    if (phones[static_cast<std::size_t>(i)].pause) continue;
    if (first < 0) first = i;
    last = i;
  }
  if (first < 0 || last <= first) return kNaN;
  const TimedPhone& v1 = phones[static_cast<std::size_t>(first)];
  const TimedPhone& v2 = phones[static_cast<std::size_t>(last)];
  const Eigen::VectorXd pr = params.Column(LabialParam::kPR);
  const auto [a0, a1] = FrameRange(params, v1.start_s, v1.end_s);
  const auto [b0, b1] = FrameRange(params, v2.start_s, v2.end_s);
  const double low = pr.segment(a0, a1 - a0 + 1).minCoeff();
  Eigen::Index peak_frame;
  const double high = pr.segment(b0, b1 - b0 + 1).maxCoeff(&peak_frame);
  peak_frame += b0;
  if (high - low < 1.0) return kNaN;
  const double threshold = low + 0.1 * (high - low);
  Eigen::Index f = peak_frame;
  while (f > a0 && pr(f - 1) > threshold) --f;
  return params.time(static_cast<std::size_t>(f)) - v2.start_s;
}

RoundingPeakCheck CheckRoundingPeaks(const ParamTracks& params,
                                     const std::vector<TimedPhone>& phones,
                                     const std::vector<std::string>& rounded_vowels,
                                     const std::vector<std::string>& protruders) {
  RoundingPeakCheck check;
  const Eigen::VectorXd pr = params.Column(LabialParam::kPR);
  for (std::size_t i = 1; i + 1 < phones.size(); ++i) {
    if (!Contains(rounded_vowels, phones[i].symbol)) continue;
    // Skip tokens next to another protruding phone: their peak may be shared.
    if (Contains(protruders, phones[i - 1].symbol) || Contains(protruders, phones[i + 1].symbol) ||
        Contains(rounded_vowels, phones[i - 1].symbol) ||
        Contains(rounded_vowels, phones[i + 1].symbol)) {
      continue;
    }
    const double t0 = 0.5 * (phones[i - 1].start_s + phones[i - 1].end_s);
    const double t1 = 0.5 * (phones[i + 1].start_s + phones[i + 1].end_s);
    const auto [f0, f1] = FrameRange(params, t0, t1);
    Eigen::Index peak;
    pr.segment(f0, f1 - f0 + 1).maxCoeff(&peak);
    const double t = params.time(static_cast<std::size_t>(f0 + peak));
    ++check.tokens;
    if (t >= phones[i].start_s - 0.02 && t <= phones[i].end_s + 0.04) ++check.peaks_in_vowel;
  }
  return check;
}

double WorstClosure(const ParamTracks& params, const std::vector<TimedPhone>& phones,
                    const std::vector<std::string>& closures, double closure_mm) {
  double worst = kNaN;
  const Eigen::VectorXd la = params.Column(LabialParam::kLA);
  for (const TimedPhone& p : phones) {
    if (!Contains(closures, p.symbol)) continue;
    const auto [f0, f1] = FrameRange(params, p.start_s, p.end_s);
    const double m = la.segment(f0, f1 - f0 + 1).minCoeff() - closure_mm;
    worst = std::isnan(worst) ? m : std::max(worst, m);
  }
  return worst;
}

}  // namespace labial::sim
