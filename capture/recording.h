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
//  - anything else: a video file, decoded with FFmpeg directly (capture/video.h: straight to grey,
//    frame and slice threads), or with cv::VideoCapture when FFmpeg cannot open it (or on request).
// Both cameras are decoded concurrently, each in its own thread, a few frames ahead of Next()
// (RecordingOptions::read_ahead), so that decoding overlaps the caller's work on a frame.

#include <any>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace labial::capture {

enum class VideoBackend {
  kFfmpeg,  // capture/video.h's VideoReader; cv::VideoCapture for files FFmpeg cannot open
  kOpenCv,  // cv::VideoCapture (then BGR -> grey with cv::cvtColor)
};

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
  // Video decoder.
  VideoBackend video_backend = VideoBackend::kFfmpeg;
  // FFmpeg decoding threads per video (frame and slice threads); 0: the cores shared by the two
  // cameras (half of them each, at least 1) with read-ahead, all of them without.
  int decoder_threads = 0;
  // Frames each camera decodes ahead of Next() in its own thread (a bounded queue per camera);
  // 0: no background threads, Next() decodes both frames itself.
  int read_ahead = 4;

  bool Check() const;
  // Every option that changes results, by name (for the fingerprint, core/io/fingerprint.h).
  std::map<std::string, std::string> ToMap() const;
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
  // Videos: how they are decoded ("ffmpeg ffv1 bgr0, 2 frame+slice threads", "opencv").
  std::string decoder;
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
  // What StereoRecording::SetFrameWork's function returned for each camera's image (empty for a
  // dropped frame or without a frame work).
  std::any left_result;
  std::any right_result;
};

// Work on one camera's decoded image (camera 0: left, 1: right), run in that camera's read-ahead
// thread right after decoding: per-camera processing overlaps decoding and the other camera.
// Called for one camera from one thread at a time, for the two cameras concurrently.
using FrameWork = std::function<std::any(int camera, std::int64_t index, const cv::Mat& image)>;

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
  // Runs `work` on every frame Next() delivers from now on (in the read-ahead threads; in Next()
  // itself without read-ahead); its results come in StereoFrame::left_result / right_result, and
  // what it throws is rethrown by Next() for that frame.
  void SetFrameWork(FrameWork work);
  // Threads decoding: the background readers (one per camera, 0 without read-ahead) and the
  // FFmpeg threads of each video camera.
  int reader_threads() const;
  int decoder_threads_per_camera() const;

 private:
  class Source;
  class ReadAhead;
  RecordingOptions options_;
  RecordingCheck check_;
  std::unique_ptr<Source> left_;
  std::unique_ptr<Source> right_;
  std::unique_ptr<ReadAhead> left_ahead_;  // after the sources: stopped before they go
  std::unique_ptr<ReadAhead> right_ahead_;
  std::int64_t next_ = 0;
  FrameWork work_;
};

// Whether `source` names an image sequence (printf pattern or glob) rather than a video file.
bool IsImageSequence(const std::string& source);

}  // namespace labial::capture

#endif  // LABIAL_CAPTURE_RECORDING_H_
