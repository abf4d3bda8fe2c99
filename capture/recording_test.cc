#include "capture/recording.h"

#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "capture/video.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/testing/testing.h"

namespace labial::capture {
namespace {

void WriteFrame(const std::filesystem::path& path, int value) {
  std::filesystem::create_directories(path.parent_path());
  cv::imwrite(path.string(), cv::Mat(24, 32, CV_8UC1, cv::Scalar(value)));
}

std::string Name(const char* side, int n) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%s/%05d.png", side, n);
  return buffer;
}

TEST(RecordingOptions, DefaultsAreValid) { EXPECT_TRUE(RecordingOptions().Check()); }

// Captured items are fingerprinted with ToMap() (tracking/capture_pipeline.h): every option that
// changes the frames shows in it, every key is tested, and the threads do not show.
TEST(RecordingOptions, ToMapChangesWithEachOptionButThreads) {
  const std::map<std::string, std::string> reference = RecordingOptions().ToMap();
  const std::vector<std::pair<std::string, std::function<void(RecordingOptions&)>>> changes = {
      {"rate_hz", [](RecordingOptions& o) { o.rate_hz = 60; }},
      {"max_first_index", [](RecordingOptions& o) { o.max_first_index = 10; }},
      {"grayscale", [](RecordingOptions& o) { o.grayscale = false; }},
      {"max_frame_count_difference", [](RecordingOptions& o) { o.max_frame_count_difference = 2; }},
      {"max_rate_difference", [](RecordingOptions& o) { o.max_rate_difference = 0.1; }},
      {"video_backend", [](RecordingOptions& o) { o.video_backend = VideoBackend::kOpenCv; }},
  };
  ASSERT_EQ(changes.size(), reference.size());
  for (const auto& [key, change] : changes) {
    RecordingOptions options;
    change(options);
    ASSERT_TRUE(reference.count(key)) << key;
    EXPECT_NE(options.ToMap().at(key), reference.at(key)) << key;
  }
  RecordingOptions threads;
  threads.decoder_threads = 1;
  threads.read_ahead = 0;
  EXPECT_EQ(threads.ToMap(), reference);
}

TEST(StereoRecording, ReadsPrintfSequencesInStep) {
  testing::TempDir dir;
  for (int i = 0; i < 5; ++i) {
    WriteFrame(dir / Name("left", i), 10 * i);
    WriteFrame(dir / Name("right", i), 10 * i + 1);
  }
  StereoRecording rec((dir / "left/%05d.png").string(), (dir / "right/%05d.png").string());
  EXPECT_EQ(rec.num_frames(), 5);
  EXPECT_TRUE(rec.check().in_sync);
  EXPECT_TRUE(rec.check().problems.empty());
  EXPECT_EQ(rec.check().left.width, 32);
  StereoFrame f;
  int n = 0;
  while (rec.Next(&f)) {
    EXPECT_EQ(f.index, n);
    EXPECT_DOUBLE_EQ(f.time_s, n / 120.0);
    EXPECT_EQ(f.left.at<std::uint8_t>(0, 0), 10 * n);
    EXPECT_EQ(f.right.at<std::uint8_t>(0, 0), 10 * n + 1);
    ++n;
  }
  EXPECT_EQ(n, 5);
  rec.Seek(3);
  ASSERT_TRUE(rec.Next(&f));
  EXPECT_EQ(f.left.at<std::uint8_t>(0, 0), 30);
}

TEST(StereoRecording, ReportsDroppedFramesAndSync) {
  testing::TempDir dir;
  for (int i = 1; i <= 6; ++i) {
    if (i != 4) WriteFrame(dir / Name("left", i), i);
    WriteFrame(dir / Name("right", i), i);
  }
  StereoRecording rec((dir / "left/%05d.png").string(), (dir / "right/*.png").string());
  EXPECT_EQ(rec.num_frames(), 6);
  EXPECT_FALSE(rec.check().in_sync);
  ASSERT_EQ(rec.check().left.dropped_frames.size(), 1u);
  EXPECT_EQ(rec.check().left.dropped_frames[0], 4);
  EXPECT_EQ(rec.check().left.first_index, 1);
  EXPECT_NE(rec.check().Report().find("left camera dropped 1 frames, at stereo frames 3"),
            std::string::npos)
      << rec.check().Report();
  StereoFrame f;
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(rec.Next(&f));
  EXPECT_TRUE(f.left_dropped);
  EXPECT_TRUE(f.left.empty());
  EXPECT_FALSE(f.right_dropped);
}

TEST(StereoRecording, FrameCountMismatchIsAnErrorBeyondTolerance) {
  testing::TempDir dir;
  for (int i = 0; i < 4; ++i) WriteFrame(dir / Name("left", i), i);
  for (int i = 0; i < 3; ++i) WriteFrame(dir / Name("right", i), i);
  const std::string l = (dir / "left/%05d.png").string(), r = (dir / "right/%05d.png").string();
  EXPECT_THROW(StereoRecording(l, r), DataError);
  RecordingOptions options;
  options.max_frame_count_difference = 1;
  StereoRecording rec(l, r, options);
  EXPECT_EQ(rec.num_frames(), 3);
  EXPECT_FALSE(rec.check().in_sync);
}

TEST(StereoRecording, MissingSourcesAreDataErrors) {
  testing::TempDir dir;
  EXPECT_THROW(StereoRecording((dir / "none/%05d.png").string(), (dir / "x/%05d.png").string()),
               DataError);
  EXPECT_THROW(StereoRecording((dir / "a.avi").string(), (dir / "b.avi").string()), DataError);
}

TEST(StereoRecording, ReadsVideoFiles) {
  testing::TempDir dir;
  for (const char* side : {"l.avi", "r.avi"}) {
    cv::VideoWriter w((dir / side).string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 120,
                      cv::Size(32, 24), true);
    if (!w.isOpened()) GTEST_SKIP() << "no MJPG writer in this OpenCV build";
    for (int i = 0; i < 7; ++i)
      w.write(cv::Mat(24, 32, CV_8UC3, cv::Scalar(30 * i, 30 * i, 30 * i)));
  }
  StereoRecording rec((dir / "l.avi").string(), (dir / "r.avi").string());
  EXPECT_EQ(rec.num_frames(), 7);
  EXPECT_NEAR(rec.rate_hz(), 120, 1e-6);
  EXPECT_TRUE(rec.check().left.is_video);
  StereoFrame f;
  int n = 0;
  while (rec.Next(&f)) {
    EXPECT_EQ(f.left.channels(), 1);
    EXPECT_NEAR(f.left.at<std::uint8_t>(5, 5), 30 * n, 6);
    ++n;
  }
  EXPECT_EQ(n, 7);
}

// Colour frames of a moving dot on a gradient, different for the two cameras.
cv::Mat Scene(int camera, int i) {
  cv::Mat frame(48, 64, CV_8UC3);
  for (int y = 0; y < frame.rows; ++y) {
    for (int x = 0; x < frame.cols; ++x) {
      frame.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<std::uint8_t>(2 * x + camera * 20),
                    static_cast<std::uint8_t>(3 * y + i), static_cast<std::uint8_t>(100 + x - y));
    }
  }
  cv::circle(frame, cv::Point(8 + 3 * i, 20 + camera), 4, cv::Scalar(20, 20, 20), cv::FILLED);
  return frame;
}

// Sliced FFV1 videos per camera, the frames written kept (grey).
std::vector<cv::Mat> WriteStereoFfv1(const std::filesystem::path& dir, int frames) {
  std::vector<cv::Mat> grey;  // left, right, left, right, ...
  Ffv1Writer left(dir / "left.mkv", Ffv1WriterOptions()), right(dir / "right.mkv", {});
  for (int i = 0; i < frames; ++i) {
    for (int camera : {0, 1}) {
      const cv::Mat frame = Scene(camera, i);
      (camera == 0 ? left : right).Write(frame);
      cv::Mat g;
      cv::cvtColor(frame, g, cv::COLOR_BGR2GRAY);
      grey.push_back(g);
    }
  }
  left.Close();
  right.Close();
  return grey;
}

// The FFmpeg decoder with read-ahead threads, without them, and cv::VideoCapture: the same grey
// frames, the source's exactly (lossless FFV1 of colour frames, grey by COLOR_BGR2GRAY).
TEST(StereoRecording, VideoBackendsAndReadAheadGiveTheSameFrames) {
  testing::TempDir dir;
  const std::vector<cv::Mat> grey = WriteStereoFfv1(dir.path(), 15);
  for (const VideoBackend backend : {VideoBackend::kFfmpeg, VideoBackend::kOpenCv}) {
    for (int read_ahead : {0, 1, 4}) {
      RecordingOptions options;
      options.video_backend = backend;
      options.read_ahead = read_ahead;
      StereoRecording rec((dir / "left.mkv").string(), (dir / "right.mkv").string(), options);
      SCOPED_TRACE(rec.check().left.decoder + ", read-ahead " + std::to_string(read_ahead));
      EXPECT_EQ(rec.check().left.decoder.rfind("ffmpeg ffv1 bgr0", 0) == 0,
                backend == VideoBackend::kFfmpeg);
      EXPECT_EQ(rec.reader_threads(), read_ahead > 0 ? 2 : 0);
      EXPECT_EQ(rec.num_frames(), 15);
      StereoFrame f;
      int n = 0;
      while (rec.Next(&f)) {
        ASSERT_EQ(f.index, n);
        EXPECT_EQ(cv::norm(f.left, grey[2 * n], cv::NORM_INF), 0) << n;
        EXPECT_EQ(cv::norm(f.right, grey[2 * n + 1], cv::NORM_INF), 0) << n;
        if (n == 5) {
          rec.Seek(11);  // read-ahead restarts from the new position
          n = 11;
          continue;
        }
        ++n;
      }
      EXPECT_EQ(n, 15);
    }
  }
}

// A camera's video cut short, read ahead in its thread: the error reaches Next() at the frame
// that failed, naming the file, after the frames before it were delivered.
TEST(StereoRecording, TruncatedVideoReadAheadNamesFileAndFrame) {
  testing::TempDir dir;
  WriteStereoFfv1(dir.path(), 30);
  const auto cut = dir / "right.mkv";
  const std::string bytes = ReadFile(cut);
  WriteFileAtomically(cut, bytes.substr(0, bytes.size() / 2));
  for (const VideoBackend backend : {VideoBackend::kFfmpeg, VideoBackend::kOpenCv}) {
    RecordingOptions options;
    options.video_backend = backend;
    StereoRecording rec((dir / "left.mkv").string(), cut.string(), options);
    EXPECT_EQ(rec.num_frames(), 30);
    StereoFrame f;
    std::int64_t delivered = 0;
    try {
      while (rec.Next(&f)) ++delivered;
      ADD_FAILURE() << "no error";
    } catch (const DataError& e) {
      EXPECT_EQ(e.file(), cut);
      EXPECT_EQ(e.place(), "frame " + std::to_string(delivered));
      EXPECT_THAT(e.what(), ::testing::HasSubstr("cannot decode this video frame"));
    }
    EXPECT_GT(delivered, 5);
    EXPECT_LT(delivered, 25);
  }
}

// The frame work runs per camera on every delivered frame (in the reader threads with
// read-ahead, in Next() without), its results come with the frame, its error at its frame.
TEST(StereoRecording, FrameWorkResultsAndErrorsComeWithTheirFrame) {
  testing::TempDir dir;
  const std::vector<cv::Mat> grey = WriteStereoFfv1(dir.path(), 12);
  for (int read_ahead : {0, 3}) {
    SCOPED_TRACE("read-ahead " + std::to_string(read_ahead));
    RecordingOptions options;
    options.read_ahead = read_ahead;
    StereoRecording rec((dir / "left.mkv").string(), (dir / "right.mkv").string(), options);
    rec.SetFrameWork([](int camera, std::int64_t index, const cv::Mat& image) {
      if (camera == 1 && index == 9) throw DataError("right.mkv", "frame 9", "work failed");
      return std::any(std::make_pair(static_cast<int>(index), cv::mean(image)[0] + camera * 1000));
    });
    StereoFrame f;
    int n = 0;
    try {
      while (rec.Next(&f)) {
        const auto left = std::any_cast<std::pair<int, double>>(f.left_result);
        const auto right = std::any_cast<std::pair<int, double>>(f.right_result);
        EXPECT_EQ(left.first, n);
        EXPECT_EQ(right.first, n);
        EXPECT_DOUBLE_EQ(left.second, cv::mean(grey[2 * n])[0]);
        EXPECT_DOUBLE_EQ(right.second, cv::mean(grey[2 * n + 1])[0] + 1000);
        ++n;
      }
      ADD_FAILURE() << "the work's error did not reach Next()";
    } catch (const DataError& e) {
      EXPECT_EQ(e.place(), "frame 9");
    }
    EXPECT_EQ(n, 9);
  }
}

TEST(IsImageSequence, TellsPatternsFromVideos) {
  EXPECT_TRUE(IsImageSequence("rec/left/%05d.png"));
  EXPECT_TRUE(IsImageSequence("rec/left/*.png"));
  EXPECT_FALSE(IsImageSequence("rec/left.avi"));
}

}  // namespace
}  // namespace labial::capture
