#include "capture/video.h"

#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

extern "C" {
#include <libavformat/avformat.h>
}

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/testing/testing.h"

namespace labial::capture {
namespace {

using ::testing::HasSubstr;

// A colourful, textured frame that changes with `i` (smooth colour fields plus fine grain).
cv::Mat ColourFrame(int i, cv::Size size = cv::Size(96, 64)) {
  cv::Mat noise(size, CV_32FC3), smooth;
  cv::RNG rng(1000 + i);
  rng.fill(noise, cv::RNG::NORMAL, 0, 1);
  cv::GaussianBlur(noise, smooth, cv::Size(0, 0), 6.0);
  cv::normalize(smooth, smooth, 20, 235, cv::NORM_MINMAX);
  cv::Mat frame;
  smooth.convertTo(frame, CV_8UC3);
  cv::Mat grain(size, CV_8UC3);
  rng.fill(grain, cv::RNG::UNIFORM, 0, 12);
  frame += grain;
  cv::circle(frame, cv::Point(10 + 5 * i, 30), 6, cv::Scalar(30, 40, 50), cv::FILLED, cv::LINE_AA);
  return frame;
}

std::vector<cv::Mat> WriteFfv1(const std::filesystem::path& path, int frames, bool grey,
                               const Ffv1WriterOptions& options = Ffv1WriterOptions()) {
  Ffv1Writer writer(path, options);
  std::vector<cv::Mat> written;
  for (int i = 0; i < frames; ++i) {
    cv::Mat frame = ColourFrame(i);
    if (grey) cv::cvtColor(frame, frame, cv::COLOR_BGR2GRAY);
    writer.Write(frame);
    written.push_back(frame);
  }
  EXPECT_EQ(writer.frames_written(), frames);
  writer.Close();
  return written;
}

std::vector<cv::Mat> ReadAll(const std::filesystem::path& path,
                             const VideoReaderOptions& options = VideoReaderOptions()) {
  VideoReader reader(path, options);
  std::vector<cv::Mat> frames;
  cv::Mat frame;
  while (reader.Read(&frame)) frames.push_back(frame);
  return frames;
}

// cv::VideoCapture + COLOR_BGR2GRAY: what the OpenCV way gives.
std::vector<cv::Mat> ReadWithOpenCv(const std::filesystem::path& path) {
  cv::VideoCapture capture(path.string(), cv::CAP_FFMPEG);
  EXPECT_TRUE(capture.isOpened()) << path;
  std::vector<cv::Mat> frames;
  cv::Mat bgr, grey;
  while (capture.read(bgr)) {
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    frames.push_back(grey.clone());
  }
  return frames;
}

double MaxDifference(const cv::Mat& a, const cv::Mat& b) {
  EXPECT_EQ(a.size(), b.size());
  EXPECT_EQ(a.type(), b.type());
  return cv::norm(a, b, cv::NORM_INF);
}

double MeanDifference(const cv::Mat& a, const cv::Mat& b) {
  return cv::norm(a, b, cv::NORM_L1) / static_cast<double>(a.total() * a.channels());
}

TEST(VideoOptions, DefaultsAreValid) {
  EXPECT_TRUE(VideoReaderOptions().Check());
  EXPECT_TRUE(Ffv1WriterOptions().Check());
  Ffv1WriterOptions bad;
  bad.slices = 0;
  EXPECT_FALSE(bad.Check());
  VideoReaderOptions negative;
  negative.threads = -1;
  EXPECT_FALSE(negative.Check());
}

// Lossless colour FFV1 (bgr0): colour frames come back bit for bit, grey ones are exactly
// cv::VideoCapture's frames through COLOR_BGR2GRAY.
TEST(VideoReader, ColourFfv1IsExactAndItsGreyIsOpenCvsGrey) {
  testing::TempDir dir;
  const auto path = dir / "colour.mkv";
  const std::vector<cv::Mat> written = WriteFfv1(path, 12, /*grey=*/false);
  VideoReader reader(path);
  EXPECT_EQ(reader.codec_name(), "ffv1");
  EXPECT_EQ(reader.pixel_format(), "bgr0");
  EXPECT_EQ(reader.width(), 96);
  EXPECT_EQ(reader.height(), 64);
  EXPECT_NEAR(reader.rate_hz(), 120.0, 1e-6);
  EXPECT_EQ(reader.num_frames(), 12);

  VideoReaderOptions colour;
  colour.grayscale = false;
  const std::vector<cv::Mat> bgr = ReadAll(path, colour);
  ASSERT_EQ(bgr.size(), written.size());
  for (std::size_t i = 0; i < bgr.size(); ++i) EXPECT_EQ(MaxDifference(bgr[i], written[i]), 0) << i;

  const std::vector<cv::Mat> grey = ReadAll(path);
  const std::vector<cv::Mat> opencv = ReadWithOpenCv(path);
  ASSERT_EQ(grey.size(), written.size());
  ASSERT_EQ(opencv.size(), written.size());
  for (std::size_t i = 0; i < grey.size(); ++i) {
    EXPECT_EQ(grey[i].type(), CV_8UC1);
    EXPECT_EQ(MaxDifference(grey[i], opencv[i]), 0) << i;
  }
}

TEST(VideoReader, GreyFfv1IsTheSourceExactly) {
  testing::TempDir dir;
  const auto path = dir / "grey.avi";
  const std::vector<cv::Mat> written = WriteFfv1(path, 9, /*grey=*/true);
  VideoReader reader(path);
  EXPECT_EQ(reader.pixel_format(), "gray");
  EXPECT_EQ(reader.num_frames(), 9);
  const std::vector<cv::Mat> grey = ReadAll(path);
  ASSERT_EQ(grey.size(), written.size());
  for (std::size_t i = 0; i < grey.size(); ++i) EXPECT_EQ(MaxDifference(grey[i], written[i]), 0);
}

// A lossy YUV codec written by OpenCV: the luma plane (full-range MJPEG; limited-range MPEG-4,
// stretched 16..235 -> 0..255) against cv::VideoCapture's decode -> BGR -> grey of the same
// bitstream. They differ by the rounding of the round trip through RGB, at most 3 grey levels and
// 1.5 on average; swscale's fast YUV -> RGB path also darkens limited-range video by ~1.3 levels,
// which the luma does not: its mean level is at least as close to the source frames' grey.
TEST(VideoReader, YuvLumaMatchesOpenCvsGreyWithinRounding) {
  int codecs = 0;
  for (const auto& [fourcc, name] :
       {std::pair{cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), "mjpg.avi"},
        std::pair{cv::VideoWriter::fourcc('F', 'M', 'P', '4'), "mpeg4.avi"}}) {
    testing::TempDir dir;
    const auto path = dir / name;
    {
      cv::VideoWriter writer(path.string(), cv::CAP_FFMPEG, fourcc, 30.0, cv::Size(96, 64), true);
      if (!writer.isOpened()) continue;
      for (int i = 0; i < 8; ++i) writer.write(ColourFrame(i));
    }
    ++codecs;
    VideoReader reader(path);
    SCOPED_TRACE(reader.codec_name() + " " + reader.pixel_format());
    const std::vector<cv::Mat> grey = ReadAll(path);
    const std::vector<cv::Mat> opencv = ReadWithOpenCv(path);
    ASSERT_EQ(grey.size(), 8u);
    ASSERT_EQ(opencv.size(), 8u);
    for (std::size_t i = 0; i < grey.size(); ++i) {
      cv::Mat source;
      cv::cvtColor(ColourFrame(static_cast<int>(i)), source, cv::COLOR_BGR2GRAY);
      const double ours_bias = cv::mean(grey[i])[0] - cv::mean(source)[0];
      const double opencv_bias = cv::mean(opencv[i])[0] - cv::mean(source)[0];
      EXPECT_LE(MaxDifference(grey[i], opencv[i]), 3) << i;
      EXPECT_LT(MeanDifference(grey[i], opencv[i]), 1.5) << i;
      EXPECT_LE(std::abs(ours_bias), std::abs(opencv_bias) + 0.1) << i;
    }
  }
  if (codecs == 0) GTEST_SKIP() << "no MJPG or MPEG-4 writer in this OpenCV build";
}

// Colour stored as YUV 4:2:0 (as cameras deliver it): the grey is the source's grey within
// rounding (the luma stretch: at most 2 levels), and cv::VideoCapture's grey (through swscale's
// YUV -> BGR) within 3.
TEST(VideoReader, Yuv420Ffv1GreyIsTheSourcesGreyWithinRounding) {
  testing::TempDir dir;
  const auto path = dir / "yuv.mkv";
  Ffv1WriterOptions options;
  options.yuv420 = true;
  const std::vector<cv::Mat> written = WriteFfv1(path, 6, /*grey=*/false, options);
  VideoReader reader(path);
  EXPECT_EQ(reader.pixel_format(), "yuv420p");
  const std::vector<cv::Mat> grey = ReadAll(path);
  const std::vector<cv::Mat> opencv = ReadWithOpenCv(path);
  ASSERT_EQ(grey.size(), written.size());
  ASSERT_EQ(opencv.size(), written.size());
  for (std::size_t i = 0; i < grey.size(); ++i) {
    cv::Mat source;
    cv::cvtColor(written[i], source, cv::COLOR_BGR2GRAY);
    EXPECT_LE(MaxDifference(grey[i], source), 2) << i;
    EXPECT_LE(MaxDifference(grey[i], opencv[i]), 3) << i;
  }
  EXPECT_THROW(
      {
        Ffv1Writer odd(dir / "odd.mkv", options);
        odd.Write(ColourFrame(0, cv::Size(33, 20)));
      },
      DataError);
}

TEST(VideoReader, DecodesWithTheThreadsAskedFor) {
  testing::TempDir dir;
  const auto path = dir / "sliced.mkv";
  Ffv1WriterOptions sliced;
  sliced.slices = 6;
  const std::vector<cv::Mat> written = WriteFfv1(path, 10, /*grey=*/false, sliced);
  for (int threads : {1, 2, 3}) {
    VideoReaderOptions options;
    options.threads = threads;
    VideoReader reader(path, options);
    EXPECT_EQ(reader.threads(), threads);
    EXPECT_EQ(reader.thread_kind() == "none", threads == 1) << reader.thread_kind();
    const std::vector<cv::Mat> grey = ReadAll(path, options);
    ASSERT_EQ(grey.size(), written.size());
    for (std::size_t i = 0; i < grey.size(); ++i) {
      cv::Mat expected;
      cv::cvtColor(written[i], expected, cv::COLOR_BGR2GRAY);
      EXPECT_EQ(MaxDifference(grey[i], expected), 0) << threads << " threads, frame " << i;
    }
  }
}

TEST(VideoReader, SeeksForwardAndBack) {
  testing::TempDir dir;
  const auto path = dir / "seek.mkv";
  const std::vector<cv::Mat> written = WriteFfv1(path, 10, /*grey=*/true);
  VideoReader reader(path);
  cv::Mat frame;
  for (std::int64_t index : {6, 2, 2, 9, 0}) {
    reader.Seek(index);
    EXPECT_EQ(reader.next_index(), index);
    ASSERT_TRUE(reader.Read(&frame));
    EXPECT_EQ(MaxDifference(frame, written[static_cast<std::size_t>(index)]), 0) << index;
  }
  reader.Seek(10);
  EXPECT_FALSE(reader.Read(&frame));
}

// Cut in half: the frames before the cut decode, then a DataError names the file and the frame.
TEST(VideoReader, TruncatedVideoIsADataErrorNamingFileAndFrame) {
  for (const char* name : {"cut.mkv", "cut.avi"}) {
    testing::TempDir dir;
    const auto path = dir / name;
    const std::vector<cv::Mat> written = WriteFfv1(path, 20, /*grey=*/false);
    const std::string bytes = ReadFile(path);
    WriteFileAtomically(path, bytes.substr(0, bytes.size() / 2));
    VideoReader reader(path);
    EXPECT_EQ(reader.num_frames(), 20) << name;
    cv::Mat frame;
    int good = 0;
    try {
      while (reader.Read(&frame)) {
        cv::Mat expected;
        cv::cvtColor(written[static_cast<std::size_t>(good)], expected, cv::COLOR_BGR2GRAY);
        EXPECT_EQ(MaxDifference(frame, expected), 0) << name << " frame " << good;
        ++good;
      }
      ADD_FAILURE() << name << ": no error after " << good << " frames";
    } catch (const DataError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.place(), "frame " + std::to_string(good));
      EXPECT_THAT(e.what(), HasSubstr("cannot decode this video frame (truncated or damaged"));
    }
    EXPECT_GE(good, 5) << name;
    EXPECT_LT(good, 12) << name;
  }
}

TEST(VideoReader, NotAVideoIsADataErrorNamingTheFile) {
  testing::TempDir dir;
  EXPECT_THROW(VideoReader(dir / "missing.mkv"), DataError);
  const auto text = dir / "notes.mkv";
  WriteFileAtomically(text, "not a video at all\n");
  try {
    VideoReader reader(text);
    FAIL() << "opened a text file";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), text);
  }
}

TEST(Ffv1Writer, WritesVersion3WithKeyFramesOnlyAtTheRate) {
  testing::TempDir dir;
  const auto path = dir / "v3.mkv";
  Ffv1WriterOptions options;
  options.slices = 4;
  options.rate_hz = 59.94;
  WriteFfv1(path, 5, /*grey=*/false, options);
  cv::VideoCapture capture(path.string(), cv::CAP_FFMPEG);
  ASSERT_TRUE(capture.isOpened());
  EXPECT_NEAR(capture.get(cv::CAP_PROP_FPS), 59.94, 1e-3);
  VideoReader reader(path);
  EXPECT_NEAR(reader.rate_hz(), 59.94, 1e-3);
  EXPECT_EQ(reader.num_frames(), 5);
  // FFmpeg's own view: FFV1 version >= 2 keeps its configuration record (slice layout, CRCs) in
  // the stream's extradata (versions 0 and 1 have none); every packet is a key frame.
  AVFormatContext* format = nullptr;
  ASSERT_EQ(avformat_open_input(&format, path.c_str(), nullptr, nullptr), 0);
  ASSERT_GE(avformat_find_stream_info(format, nullptr), 0);
  EXPECT_GT(format->streams[0]->codecpar->extradata_size, 0);
  AVPacket* packet = av_packet_alloc();
  int packets = 0, keys = 0;
  while (av_read_frame(format, packet) >= 0) {
    ++packets;
    keys += (packet->flags & AV_PKT_FLAG_KEY) != 0;
    av_packet_unref(packet);
  }
  av_packet_free(&packet);
  avformat_close_input(&format);
  EXPECT_EQ(packets, 5);
  EXPECT_EQ(keys, 5);
}

TEST(Ffv1Writer, RejectsFramesOfAnotherSizeNamingTheFrame) {
  testing::TempDir dir;
  const auto path = dir / "sizes.mkv";
  Ffv1Writer writer(path, Ffv1WriterOptions());
  writer.Write(ColourFrame(0));
  writer.Write(ColourFrame(1));
  try {
    writer.Write(ColourFrame(2, cv::Size(32, 32)));
    FAIL() << "accepted a frame of another size";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.place(), "frame 2");
  }
  EXPECT_FALSE(std::filesystem::exists(path));  // nothing until Close()
  writer.Close();
  EXPECT_EQ(ReadAll(path).size(), 2u);
  EXPECT_THROW(Ffv1Writer(dir / "x.unknownextension", Ffv1WriterOptions()), DataError);
}

}  // namespace
}  // namespace labial::capture
