#ifndef LABIAL_PARAMS_SMOOTH_CSV_H_
#define LABIAL_PARAMS_SMOOTH_CSV_H_

// `labial smooth`: smoothing splines over the channels of a CSV file. First column time in s
// (strictly increasing), the other columns channels; an optional header line (kept); empty fields
// and "nan" are gaps. Every channel is smoothed on its own (GCV unless options.lam >= 0) and
// written at the input times; times before a channel's first or after its last sample are "nan".

#include <filesystem>
#include <string>
#include <vector>

#include "core/numerics/smoothing_spline.h"

namespace labial {

struct CsvSmoothing {
  std::vector<std::string> channels;  // header names, or "c1", "c2", ...
  std::size_t rows = 0;
  std::vector<SmoothingSplineSummary> summaries;  // one per channel
};

// Reads `input`, writes `output` atomically. Throws DataError naming the file and line.
CsvSmoothing SmoothCsvFile(const std::filesystem::path& input, const std::filesystem::path& output,
                           const SmoothingSplineOptions& options);

}  // namespace labial

#endif  // LABIAL_PARAMS_SMOOTH_CSV_H_
