#ifndef LABIAL_CAPTURE_C3D_H_
#define LABIAL_CAPTURE_C3D_H_

// C3D files (c3d.org): 3D point data with labels and rates.
//
// Reader: the three processor formats (Intel/PC, DEC/VAX, SGI/MIPS: byte order and the VAX float
// layout), integer storage (POINT:SCALE > 0, coordinates times |scale|) and float storage
// (POINT:SCALE < 0), POINT:LABELS (+ LABELS2..), POINT:RATE, POINT:UNITS (m, cm, mm -> mm), the
// residual word: negative = invalid point (a gap, NaN). Analog data are skipped.
//
// Damaged parameter sections: the parameter chain is walked with bounds checks. A group or
// parameter record that points outside the parameter section ends the walk (documented recovery):
// the parameters read so far are kept, C3dFile::warnings says where the walk stopped, and the
// header's own point count, rate and scale are used for whatever POINT parameters are missing.
// When neither gives a usable description of the data (no point count, or data section outside
// the file), ReadC3d throws DataError naming the file and the byte offset.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/tracks.h"

namespace labial::capture {

enum class C3dProcessor { kIntel = 84, kDec = 85, kMips = 86 };

struct C3dFile {
  MarkerTracks tracks;        // positions in mm, gaps NaN; names from POINT:LABELS (or "M001"..)
  Eigen::MatrixXd residuals;  // frames x markers, as stored (scaled); NaN for gaps
  C3dProcessor processor = C3dProcessor::kIntel;
  bool float_storage = false;
  double scale = 1.0;                     // POINT:SCALE as stored
  std::string units = "mm";               // POINT:UNITS as stored
  int first_frame = 1;                    // header word 4 (1-based)
  std::vector<std::string> descriptions;  // POINT:DESCRIPTIONS
  // Every parameter read, as "GROUP:NAME" -> values rendered as text (for reports and tests).
  std::map<std::string, std::vector<std::string>> parameters;
  std::vector<std::string> warnings;  // recoveries made while reading
};

// Reads a C3D file. Throws DataError ("FILE: byte N: ...") for a file that is not C3D, is
// truncated, or cannot be recovered (see above). Never crashes on damaged input.
C3dFile ReadC3d(const std::filesystem::path& path);
// The same from memory (`name` is used in errors).
C3dFile ParseC3d(const std::string& bytes, const std::filesystem::path& name);

struct C3dWriteOptions {
  // Residual written for valid points (>= 0; 0 means "computed, residual unknown").
  double residual = 0.0;
  bool Check() const;
};

// Writes `tracks` as C3D, Intel processor, float storage (POINT:SCALE = -1), units mm, one
// residual word per point (-1 for gaps), POINT:LABELS (LABELS2.. past 255 markers), POINT:RATE,
// TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD (so more than 65535 frames are allowed).
// Atomically. Names longer than 32 characters are an error (DataError).
void WriteC3d(const std::filesystem::path& path, const MarkerTracks& tracks,
              const C3dWriteOptions& options = C3dWriteOptions());

}  // namespace labial::capture

#endif  // LABIAL_CAPTURE_C3D_H_
