#ifndef LABIAL_CAPTURE_VIDEO_H_
#define LABIAL_CAPTURE_VIDEO_H_

// Video files through FFmpeg (libavformat + libavcodec) directly, for speed:
//  - VideoReader decodes straight to the grey image marker detection works on (the luma plane of
//    YUV and grey codecs, one cv::cvtColor pass from packed RGB ones), with libavcodec's frame and
//    slice threads, instead of cv::VideoCapture's decode -> BGR24 -> grey;
//  - Ffv1Writer writes lossless FFV1 version 3 with slices and every frame a key frame, so that a
//    recording decodes in parallel (slice threads inside a frame, frame threads across frames).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

namespace labial::capture {

struct VideoReaderOptions {
  // Grey (CV_8UC1) frames, else BGR (CV_8UC3) as cv::VideoCapture gives them.
  bool grayscale = true;
  // libavcodec decoding threads for this video (frame and slice threads, as the codec allows);
  // 1: decoding in the calling thread; 0: FFmpeg's automatic choice (one per core).
  int threads = 0;

  bool Check() const;
};

// Reads one video file frame by frame. Not thread-safe; one reader per thread.
//
// Grey frames: for 8-bit YUV and grey formats the luma plane itself (full-range), limited-range
// luma (16..235) stretched to 0..255 as an RGB conversion would; for packed 8-bit RGB the
// cv::cvtColor grey of the decoded pixels (identical to cv::VideoCapture + COLOR_BGR2GRAY);
// anything else through swscale to BGR24 first, as cv::VideoCapture does.
class VideoReader {
 public:
  // Throws DataError naming the file when it does not exist, is no video FFmpeg can open, has no
  // video stream or no decoder for it.
  explicit VideoReader(const std::filesystem::path& path,
                       const VideoReaderOptions& options = VideoReaderOptions());
  ~VideoReader();
  VideoReader(const VideoReader&) = delete;
  VideoReader& operator=(const VideoReader&) = delete;

  int width() const;
  int height() const;
  // The stream's frame rate (average, else nominal); 0 when the container gives none, Hz.
  double rate_hz() const;
  // Frames the container announces (its frame count, else duration x rate, rounded, as
  // cv::VideoCapture counts them); 0 when unknown.
  std::int64_t num_frames() const;
  // "ffv1", "mjpeg", ... (libavcodec's decoder); the decoded pixel format ("bgr0", "yuv420p",
  // ...).
  std::string codec_name() const;
  std::string pixel_format() const;
  // libavcodec's threads, and whether they split frames, slices or both ("frame", "slice",
  // "frame+slice", "none").
  int threads() const;
  std::string thread_kind() const;

  // Decodes the next frame into *image (a new buffer each time); false at the end of the stream.
  // Throws DataError(file, "frame N", "cannot decode this video frame (truncated or damaged
  // video)") when a frame cannot be decoded (libavcodec reports it damaged, e.g. a slice's CRC
  // mismatch), or when the stream ends before num_frames() frames.
  bool Read(cv::Mat* image);
  // 0-based number of the frame the next Read() returns.
  std::int64_t next_index() const;
  // The next Read() returns frame `index` (decoding forward from the start or from here).
  void Seek(std::int64_t index);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

struct Ffv1WriterOptions {
  double rate_hz = 120.0;  // Hz
  // FFV1 slices per frame (libavcodec rounds up to a count it supports: 4, 6, 9, 12, 16, 24, ...):
  // slice threads decode them in parallel.
  int slices = 4;
  // Frames between key frames; 1 (every frame a key frame) lets frame threads decode frames in
  // parallel and makes seeking exact and cheap, for a few percent more bytes.
  int gop = 1;
  // Colour frames stored as BT.601 limited-range YUV 4:2:0, as colour cameras deliver them (and
  // as cv::cvtColor's COLOR_BGR2YUV_I420 computes it): half the data of bgr0, so about half the
  // decoding work, lossless in luma up to rounding, chroma subsampled. Even sizes only.
  bool yuv420 = false;
  // Range coding (FFV1 coder 2, libavcodec's custom state table) instead of libavcodec's
  // default Golomb-Rice: ~20% fewer bytes on tracking_bench's recordings, ~1.2x slower to decode.
  bool range_coder = false;

  bool Check() const;
};

// Writes a lossless FFV1 (version 3, slice CRCs) video; the container follows the file name's
// extension (.mkv, .avi, .nut, ...). Frames: CV_8UC1 (stored grey) or CV_8UC3 BGR (stored bgr0,
// or yuv420p with Ffv1WriterOptions::yuv420),
// all of the first frame's size and type. Written under a temporary name and renamed into place
// by Close(); without Close() nothing is left behind.
class Ffv1Writer {
 public:
  // Throws DataError naming the file when the container or codec cannot be set up.
  Ffv1Writer(const std::filesystem::path& path, const Ffv1WriterOptions& options);
  ~Ffv1Writer();
  Ffv1Writer(const Ffv1Writer&) = delete;
  Ffv1Writer& operator=(const Ffv1Writer&) = delete;

  // Throws DataError naming the file and frame on a size or type change or an encoder failure.
  void Write(const cv::Mat& image);
  // Flushes the encoder, finishes the container, renames it into place.
  void Close();
  std::int64_t frames_written() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace labial::capture

#endif  // LABIAL_CAPTURE_VIDEO_H_
