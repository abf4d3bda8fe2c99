#include "params/smooth_csv.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace labial {
namespace {

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    const auto a = field.find_first_not_of(" \t\r");
    const auto b = field.find_last_not_of(" \t\r");
    out.push_back(a == std::string::npos ? "" : field.substr(a, b - a + 1));
  }
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

bool ParseNumber(const std::string& s, double* v) {
  if (s.empty() || s == "nan" || s == "NaN" || s == "NA") {
    *v = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

}  // namespace

CsvSmoothing SmoothCsvFile(const std::filesystem::path& input, const std::filesystem::path& output,
                           const SmoothingSplineOptions& options) {
  if (!options.Check()) throw UsageError("smooth: invalid spline options");
  const std::string text = ReadFile(input);
  std::istringstream in(text);
  std::string line;
  std::size_t line_no = 0;
  std::string header;
  CsvSmoothing result;
  std::vector<double> times;
  std::vector<std::vector<double>> columns;
  std::vector<std::size_t> lines;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::vector<std::string> f = SplitFields(line);
    double t;
    if (times.empty() && header.empty() && !ParseNumber(f[0], &t)) {
      header = line;
      for (std::size_t c = 1; c < f.size(); ++c) result.channels.push_back(f[c]);
      continue;
    }
    if (f.size() < 2)
      throw DataError(input, LinePlace(line_no), "expected time and at least one channel");
    if (columns.empty()) {
      columns.resize(f.size() - 1);
      if (result.channels.empty()) {
        for (std::size_t c = 1; c < f.size(); ++c) result.channels.push_back(fmt::format("c{}", c));
      }
      if (result.channels.size() != columns.size()) {
        throw DataError(input, LinePlace(line_no),
                        fmt::format("{} channels, but the header names {}", columns.size(),
                                    result.channels.size()));
      }
    }
    if (f.size() != columns.size() + 1) {
      throw DataError(input, LinePlace(line_no),
                      fmt::format("expected {} fields, found {}", columns.size() + 1, f.size()));
    }
    for (std::size_t c = 0; c < f.size(); ++c) {
      double v;
      if (!ParseNumber(f[c], &v) || (c == 0 && !std::isfinite(v))) {
        throw DataError(
            input, LinePlace(line_no),
            fmt::format("field {} '{}' is not a number{}", c + 1, f[c], c == 0 ? " (time)" : ""));
      }
      if (c == 0) {
        if (!times.empty() && !(v > times.back())) {
          throw DataError(
              input, LinePlace(line_no),
              fmt::format("time {} is not after the previous line's {}", v, times.back()));
        }
        times.push_back(v);
      } else {
        columns[c - 1].push_back(v);
      }
    }
    lines.push_back(line_no);
  }
  if (times.empty()) throw DataError(input, "", "no data rows");
  const Eigen::Index n = static_cast<Eigen::Index>(times.size());
  const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(times.data(), n);
  Eigen::MatrixXd out(n, columns.size());
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const Eigen::VectorXd y = Eigen::Map<const Eigen::VectorXd>(columns[c].data(), n);
    out.col(c).setConstant(std::numeric_limits<double>::quiet_NaN());
    SmoothingSplineSummary s;
    if (y.array().isFinite().any()) {
      const SmoothingSpline spline = SmoothingSpline::Fit(x, y, Eigen::VectorXd(), options, &s);
      for (Eigen::Index i = 0; i < n; ++i) {
        if (x[i] >= spline.first_knot() && x[i] <= spline.last_knot())
          out(i, c) = spline.Evaluate(x[i]);
      }
    }
    result.summaries.push_back(s);
  }
  std::string text_out;
  text_out += header.empty() ? "time_s" : SplitFields(header)[0];
  for (const std::string& name : result.channels) text_out += "," + name;
  text_out += "\n";
  for (Eigen::Index i = 0; i < n; ++i) {
    text_out += fmt::format("{}", times[i]);
    for (Eigen::Index c = 0; c < out.cols(); ++c) {
      text_out += std::isfinite(out(i, c)) ? fmt::format(",{}", out(i, c)) : std::string(",nan");
    }
    text_out += "\n";
  }
  WriteFileAtomically(output, text_out);
  result.rows = times.size();
  return result;
}

}  // namespace labial
