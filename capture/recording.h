#ifndef LABIAL_CAPTURE_RECORDING_H_
#define LABIAL_CAPTURE_RECORDING_H_

// Stereo recordings: one image sequence or one video file per camera, read frame by frame in step.
//
// A source is either
//  - a printf pattern with one integer conversion ("rec/left/%05d.png"): frames are the files that
//    exist for consecutive numbers from the first one found (searched from 0 and 1, up to
//    RecordingOptions::max_first_index); a missing number inside the range is a dropped frame;
//  - a glob ("rec/left/*.png"): the sorted matching files; the frame number is the last run of
//    digits in each file name, so a missing number is a dropped frame;
//  - anything else: a video file read with cv::VideoCapture.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace labial::capture {

struct RecordingOptions {
  // Image sequences: frame rate to report (videos give their own), Hz.
  double rate_hz = 120.0;
  // printf patterns: the first frame number is searched in [0, max_first_index].
  int max_first_index = 1000;
  // Read images as grey (CV_8UC1) rather than colour (CV_8UC3).
  bool grayscale = true;
  // Tolerated difference in frame count between the cameras before Open() fails; within it,
  // the recording is cut to the shorter camera and the difference reported.
  int max_frame_count_difference = 0;
  // Relative tolerance between the two cameras' frame rates (videos).
  double max_rate_difference = 1e-3;

  bool Check() const;
};

// What Open() found out about one camera's source.
struct SourceInfo {
  std::string source;  // as given
  bool is_video = false;
  int width = 0;
  int height = 0;
  double rate_hz = 0.0;
  std::int64_t num_frames = 0;               // frames the reader will deliver (after the first)
  std::int64_t first_index = 0;              // image sequences: number of the first file
  std::vector<std::int64_t> dropped_frames;  // frame numbers missing inside the sequence
};

// Frame-count and sync check of a stereo pair.
struct RecordingCheck {
  SourceInfo left;
  SourceInfo right;
  std::int64_t num_frames = 0;        // frames delivered in step (the shorter camera)
  bool in_sync = true;                // same count, same rate, same dropped frame numbers
  std::vector<std::string> problems;  // readable, one per problem found
  std::string Report() const;
};

// One stereo frame. Images are empty for a frame dropped by that camera.
struct StereoFrame {
  std::int64_t index = 0;  // 0-based, in step for both cameras
  double time_s = 0.0;
  cv::Mat left;
  cv::Mat right;
  bool left_dropped = false;
  bool right_dropped = false;
};

// Reads a stereo recording frame by frame. Not thread-safe; one reader per thread.
class StereoRecording {
 public:
  // Opens both sources, checks frame counts, sizes and rates. Throws DataError naming the source
  // when a source cannot be opened or the checks fail beyond the options' tolerances.
  StereoRecording(const std::string& left_source, const std::string& right_source,
                  const RecordingOptions& options = RecordingOptions());
  ~StereoRecording();
  StereoRecording(const StereoRecording&) = delete;
  StereoRecording& operator=(const StereoRecording&) = delete;

  const RecordingCheck& check() const { return check_; }
  std::int64_t num_frames() const { return check_.num_frames; }
  double rate_hz() const { return check_.left.rate_hz; }

  // Reads the next frame; false at the end. Throws DataError when a file or video frame that
  // should be there cannot be decoded (naming it and the frame).
  bool Next(StereoFrame* frame);
  // Jumps to frame `index` (0-based); the next Next() returns it.
  void Seek(std::int64_t index);

 private:
  class Source;
  RecordingOptions options_;
  RecordingCheck check_;
  std::unique_ptr<Source> left_;
  std::unique_ptr<Source> right_;
  std::int64_t next_ = 0;
};

// Whether `source` names an image sequence (printf pattern or glob) rather than a video file.
bool IsImageSequence(const std::string& source);

}  // namespace labial::capture

#endif  // LABIAL_CAPTURE_RECORDING_H_
