#ifndef LABIAL_PARAMS_MOCAP_TRACKS_H_
#define LABIAL_PARAMS_MOCAP_TRACKS_H_

// Marker tracks from the motion-capture files a manifest accepts as an item's recording, read
// through the capture readers (capture/c3d.h, trc.h, tdf.h) so that every command that loads an
// item (params, train, run, evaluate) reads them the same way:
//   C3D, TRC   the file's 3D points, mm, named by its labels
//   TDF        the vendor's 3D tracks when the file has a 3D block; otherwise its 2D centroids,
//              undistorted with its calibration, matched and triangulated across its cameras
//              (tracking/correspondence.h) and named by tracking them against the manifest's
//              marker template (tracking/marker_tracker.h), as `labial capture` names a stereo
//              recording's points
// The tracks are in the recording's frame (MarkerFrame::kWorld); ParamsFromMarkers removes head
// motion with the template's rigid markers.

#include <filesystem>
#include <string>
#include <vector>

#include "core/io/manifest.h"
#include "core/tracks.h"

namespace labial {

struct MocapTracks {
  MarkerTracks tracks;
  // How the tracks were obtained ("C3D 3D points", "TDF 2D centroids of 4 cameras triangulated")
  // and what the reader recovered from (its warnings), for the log.
  std::string source;
  std::vector<std::string> notes;
};

// Reads `file` as `format` (kC3d, kTrc or kTdf). `markers` is the manifest's marker setup: its
// template names the points triangulated from a TDF's 2D block. Throws DataError naming the file
// for a damaged file, a TDF with neither 3D tracks nor calibrated 2D centroids, or 2D centroids
// that cannot be labelled (no template, fewer than 3 of its markers found); UsageError for
// another format.
MocapTracks ReadMocapTracks(const std::filesystem::path& file, TracksFormat format,
                            const MarkerSetup& markers);

}  // namespace labial

#endif  // LABIAL_PARAMS_MOCAP_TRACKS_H_
