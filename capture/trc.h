#ifndef LABIAL_CAPTURE_TRC_H_
#define LABIAL_CAPTURE_TRC_H_

// TRC marker files (Motion Analysis / OpenSim), tab separated text:
//   PathFileType  4  (X/Y/Z)  NAME
//   DataRate CameraRate NumFrames NumMarkers Units OrigDataRate OrigDataStartFrame OrigNumFrames
//   <values>
//   Frame#  Time  M1 (3 tabs)  M2 ...
//           X1 Y1 Z1 X2 ...
//   <blank line>
//   1  0.000  x y z ...
// Empty fields are gaps (NaN); a marker is a gap unless X, Y and Z are all present. Units m, cm,
// mm are converted to mm.

#include <filesystem>
#include <string>
#include <vector>

#include "core/tracks.h"

namespace labial::capture {

struct TrcFile {
  MarkerTracks tracks;  // mm
  std::string units;    // as stored
  double camera_rate_hz = 0.0;
  int first_frame = 1;  // the Frame# of the first data row
  // Recoveries: markers without a name (called M<number>), values beyond NumMarkers (read as
  // more markers), NumFrames different from the rows found.
  std::vector<std::string> warnings;
};

// Reads a TRC file. Throws DataError naming the file and the line for an empty file, a missing
// header line, a non-numeric value or a row with the wrong number of columns.
TrcFile ReadTrc(const std::filesystem::path& path);
TrcFile ParseTrc(const std::string& text, const std::filesystem::path& name);

// Writes `tracks` as TRC (units mm, 6 decimals, gaps as empty fields). Atomically.
void WriteTrc(const std::filesystem::path& path, const MarkerTracks& tracks);

}  // namespace labial::capture

#endif  // LABIAL_CAPTURE_TRC_H_
