#ifndef LABIAL_PIPELINE_RUN_REPORT_H_
#define LABIAL_PIPELINE_RUN_REPORT_H_

#include <filesystem>

#include "core/io/manifest.h"
#include "pipeline/run.h"

namespace labial::pipeline {

// Writes DIR/report/index.html (self-contained; pipeline/report.h) for a finished run: the
// summary, the calibration, capture quality per item, the parameter tracks of a few items per
// category, the learnt sigmoids per parameter, the evaluation table and a plot per test sentence
// (read from DIR/evaluation/summary.json and its plots), and the lip animation of one test sentence
// when the evaluation wrote its predicted trajectory. Figures go to DIR/report/figures/.
// Returns the report's path. Throws DataError when it cannot be written.
std::filesystem::path WriteRunReport(const Manifest& manifest, const RunOptions& options,
                                     const RunSummary& summary);

}  // namespace labial::pipeline

#endif  // LABIAL_PIPELINE_RUN_REPORT_H_
