#include "capture/ffv1.h"

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
#include <libavutil/pixdesc.h>
}

#include "capture/video.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/testing/testing.h"

namespace labial::capture {
namespace {

using ::testing::HasSubstr;

// What libavcodec's FFV1 encoder is asked for.
struct EncodeOptions {
  AVPixelFormat format = AV_PIX_FMT_GRAY8;
  const char* coder = "rice";  // rice, range_def, range_tab
  int context = 0;
  int slices = 4;
  int gop = 1;
  int level = 3;
  bool slice_crc = true;
};

struct Encoded {
  std::vector<std::uint8_t> extradata;
  std::vector<std::vector<std::uint8_t>> packets;
  int width = 0, height = 0;
  bool opened = false;  // the encoder accepted the configuration
};

// Frames with flat areas (runs), smooth gradients, edges and noise, moving with `i`.
cv::Mat Content(int i, cv::Size size) {
  cv::Mat frame(size, CV_8UC1, cv::Scalar(20));
  cv::rectangle(frame, cv::Rect(0, 0, size.width / 2, size.height / 3), cv::Scalar(200),
                cv::FILLED);
  for (int y = size.height / 3; y < size.height; ++y) {
    for (int x = 0; x < size.width / 3; ++x) {
      frame.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>((x * 7 + y * 3 + i * 5) & 0xFF);
    }
  }
  cv::Mat noise(size, CV_8UC1);
  cv::RNG rng(77 + i);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  const cv::Rect noisy(size.width / 2, size.height / 2, size.width / 2, size.height / 2);
  noise(noisy).copyTo(frame(noisy));
  cv::Mat grain(size, CV_8UC1);
  rng.fill(grain, cv::RNG::UNIFORM, 0, 4);
  frame(cv::Rect(0, size.height / 3, size.width, size.height / 6)) +=
      grain(cv::Rect(0, size.height / 3, size.width, size.height / 6));
  cv::circle(frame, cv::Point(5 + 3 * i, size.height / 2), 4, cv::Scalar(250), cv::FILLED,
             cv::LINE_AA);
  return frame;
}

// Encodes `frames` (grey) with libavcodec's FFV1 encoder as `options` ask; chroma and alpha
// planes, when the format has them, get content of their own.
Encoded Encode(const std::vector<cv::Mat>& frames, const EncodeOptions& options) {
  Encoded out;
  const AVCodec* encoder = avcodec_find_encoder(AV_CODEC_ID_FFV1);
  EXPECT_NE(encoder, nullptr);
  AVCodecContext* codec = avcodec_alloc_context3(encoder);
  out.width = codec->width = frames[0].cols;
  out.height = codec->height = frames[0].rows;
  codec->pix_fmt = options.format;
  codec->time_base = AVRational{1, 120};
  codec->gop_size = options.gop;
  codec->level = options.level;
  codec->slices = options.slices;
  codec->thread_count = 1;
  codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av_opt_set_int(codec->priv_data, "slicecrc", options.slice_crc ? 1 : 0, 0);
  av_opt_set(codec->priv_data, "coder", options.coder, 0);
  av_opt_set_int(codec->priv_data, "context", options.context, 0);
  av_log_set_level(AV_LOG_FATAL);  // refused configurations are expected in the grid
  out.opened = avcodec_open2(codec, encoder, nullptr) == 0;
  if (!out.opened) {
    avcodec_free_context(&codec);
    return out;
  }
  out.extradata.assign(codec->extradata, codec->extradata + codec->extradata_size);
  AVFrame* frame = av_frame_alloc();
  AVPacket* packet = av_packet_alloc();
  const AVPixFmtDescriptor* desc = av_pix_fmt_desc_get(options.format);
  auto drain = [&] {
    while (avcodec_receive_packet(codec, packet) == 0) {
      out.packets.emplace_back(packet->data, packet->data + packet->size);
      av_packet_unref(packet);
    }
  };
  for (std::size_t i = 0; i < frames.size(); ++i) {
    frame->format = options.format;
    frame->width = codec->width;
    frame->height = codec->height;
    EXPECT_EQ(av_frame_get_buffer(frame, 0), 0);
    for (int y = 0; y < codec->height; ++y) {
      std::memcpy(frame->data[0] + y * frame->linesize[0], frames[i].ptr(y),
                  static_cast<std::size_t>(codec->width));
    }
    for (int p = 1; p < 4 && frame->data[p] != nullptr; ++p) {
      const bool chroma = p < 3;  // else alpha, full size
      const int pw = chroma ? AV_CEIL_RSHIFT(codec->width, desc->log2_chroma_w) : codec->width;
      const int ph = chroma ? AV_CEIL_RSHIFT(codec->height, desc->log2_chroma_h) : codec->height;
      for (int y = 0; y < ph; ++y) {
        for (int x = 0; x < pw; ++x) {
          frame->data[p][y * frame->linesize[p] + x] =
              static_cast<std::uint8_t>(((x * p) ^ (y + static_cast<int>(i))) * 13);
        }
      }
    }
    frame->pts = static_cast<std::int64_t>(i);
    EXPECT_EQ(avcodec_send_frame(codec, frame), 0);
    av_frame_unref(frame);
    drain();
  }
  avcodec_send_frame(codec, nullptr);
  drain();
  av_packet_free(&packet);
  av_frame_free(&frame);
  avcodec_free_context(&codec);
  return out;
}

// libavcodec's decode of the packets: plane 0 of each frame.
std::vector<cv::Mat> LibavcodecLuma(const Encoded& e) {
  std::vector<cv::Mat> luma;
  const AVCodec* decoder = avcodec_find_decoder(AV_CODEC_ID_FFV1);
  AVCodecContext* codec = avcodec_alloc_context3(decoder);
  codec->width = e.width;
  codec->height = e.height;
  codec->thread_count = 1;
  codec->extradata =
      static_cast<std::uint8_t*>(av_mallocz(e.extradata.size() + AV_INPUT_BUFFER_PADDING_SIZE));
  std::memcpy(codec->extradata, e.extradata.data(), e.extradata.size());
  codec->extradata_size = static_cast<int>(e.extradata.size());
  EXPECT_EQ(avcodec_open2(codec, decoder, nullptr), 0);
  AVPacket* packet = av_packet_alloc();
  AVFrame* frame = av_frame_alloc();
  auto receive = [&] {
    while (avcodec_receive_frame(codec, frame) == 0) {
      const cv::Mat plane(frame->height, frame->width, CV_8UC1, frame->data[0],
                          static_cast<std::size_t>(frame->linesize[0]));
      luma.push_back(plane.clone());
      av_frame_unref(frame);
    }
  };
  for (const auto& p : e.packets) {
    EXPECT_EQ(av_new_packet(packet, static_cast<int>(p.size())), 0);
    std::memcpy(packet->data, p.data(), p.size());
    EXPECT_EQ(avcodec_send_packet(codec, packet), 0);
    av_packet_unref(packet);
    receive();
  }
  avcodec_send_packet(codec, nullptr);
  receive();
  av_frame_free(&frame);
  av_packet_free(&packet);
  avcodec_free_context(&codec);
  return luma;
}

std::unique_ptr<Ffv1LumaDecoder> Native(const Encoded& e, std::string* why = nullptr) {
  std::string reason;
  auto decoder =
      Ffv1LumaDecoder::Create(e.extradata.data(), e.extradata.size(), e.width, e.height, &reason);
  if (why != nullptr) *why = reason;
  return decoder;
}

std::vector<cv::Mat> Frames(int n, cv::Size size) {
  std::vector<cv::Mat> frames;
  for (int i = 0; i < n; ++i) frames.push_back(Content(i, size));
  return frames;
}

// Over coders, context models, slice counts, key frame intervals, pixel formats and sizes: the
// native luma is libavcodec's luma bit for bit (and so the source, FFV1 being lossless).
TEST(Ffv1LumaDecoder, IsBitExactWithLibavcodecOverTheConfigurations) {
  int configurations = 0, refused = 0;
  for (const cv::Size size : {cv::Size(64, 48), cv::Size(67, 45)}) {
    const std::vector<cv::Mat> frames = Frames(14, size);
    for (const AVPixelFormat format :
         {AV_PIX_FMT_GRAY8, AV_PIX_FMT_YUV420P, AV_PIX_FMT_YUV444P, AV_PIX_FMT_YUVA420P}) {
      for (const char* coder : {"rice", "range_def", "range_tab"}) {
        for (const int context : {0, 1}) {
          for (const int slices : {1, 4, 24}) {
            for (const int gop : {1, 12}) {
              EncodeOptions options;
              options.format = format;
              options.coder = coder;
              options.context = context;
              options.slices = slices;
              options.gop = gop;
              const Encoded e = Encode(frames, options);
              if (!e.opened) {
                ++refused;
                continue;
              }
              SCOPED_TRACE(::testing::Message()
                           << av_get_pix_fmt_name(format) << " " << coder << " context " << context
                           << " slices " << slices << " gop " << gop << " " << size.width << "x"
                           << size.height);
              ASSERT_EQ(e.packets.size(), frames.size());
              std::string why;
              auto decoder = Native(e, &why);
              ASSERT_NE(decoder, nullptr) << why;
              // The portable Golomb-Rice code too, where the default takes BMI/LZCNT's, and
              // with an output map (reversed levels).
              auto portable = Native(e);
              portable->set_bit_instructions(false);
              EXPECT_FALSE(portable->bit_instructions());
              cv::Mat reversed(1, 256, CV_8UC1);
              for (int v = 0; v < 256; ++v) reversed.at<std::uint8_t>(v) = 255 - v;
              portable->set_output_map(reversed.ptr<std::uint8_t>());
              EXPECT_EQ(decoder->config().coder, coder[0] == 'r' && coder[1] == 'i'  ? 0
                                                 : std::string(coder) == "range_def" ? 1
                                                                                     : 2);
              const std::vector<cv::Mat> reference = LibavcodecLuma(e);
              ASSERT_EQ(reference.size(), frames.size());
              for (std::size_t i = 0; i < frames.size(); ++i) {
                cv::Mat luma(size, CV_8UC1, cv::Scalar(0));
                std::string error;
                ASSERT_TRUE(decoder->Decode(e.packets[i].data(), e.packets[i].size(), luma.data,
                                            static_cast<std::ptrdiff_t>(luma.step[0]), &error))
                    << "frame " << i << ": " << error;
                EXPECT_EQ(decoder->key_frame(), i % static_cast<std::size_t>(gop) == 0) << i;
                ASSERT_EQ(cv::norm(luma, reference[i], cv::NORM_INF), 0) << "frame " << i;
                ASSERT_EQ(cv::norm(luma, frames[i], cv::NORM_INF), 0) << "frame " << i;
                cv::Mat portable_luma(size, CV_8UC1, cv::Scalar(0));
                ASSERT_TRUE(
                    portable->Decode(e.packets[i].data(), e.packets[i].size(), portable_luma.data,
                                     static_cast<std::ptrdiff_t>(portable_luma.step[0]), &error))
                    << "frame " << i << ": " << error;
                cv::Mat mapped_reference;
                cv::LUT(reference[i], reversed, mapped_reference);
                ASSERT_EQ(cv::norm(portable_luma, mapped_reference, cv::NORM_INF), 0)
                    << "frame " << i;
              }
              ++configurations;
            }
          }
        }
      }
    }
  }
  // libavcodec refuses slice grids that do not fit odd-sized subsampled chroma; all else runs.
  EXPECT_EQ(configurations + refused, 2 * 4 * 3 * 2 * 3 * 2);
  EXPECT_GE(configurations, 240);
}

Encoded SmallEncoded(const EncodeOptions& options = EncodeOptions()) {
  Encoded e = Encode(Frames(3, cv::Size(64, 48)), options);
  EXPECT_TRUE(e.opened);
  return e;
}

// The fuzz target's input (capture/ffv1_fuzzer.cc): width - 1 and height - 1 in the low 6 bits
// of the first two bytes (bit 7 of the first: the portable Golomb-Rice code), the configuration
// record's size in two more, the record, then each packet after its 2-byte little-endian size.
std::string FuzzInput(const Encoded& e, bool portable) {
  std::string input;
  input += static_cast<char>((e.width - 1) | (portable ? 0x80 : 0));
  input += static_cast<char>(e.height - 1);
  input += static_cast<char>(e.extradata.size() & 0xFF);
  input += static_cast<char>(e.extradata.size() >> 8);
  input.append(e.extradata.begin(), e.extradata.end());
  for (const auto& p : e.packets) {
    input += static_cast<char>(p.size() & 0xFF);
    input += static_cast<char>(p.size() >> 8);
    input.append(p.begin(), p.end());
  }
  return input;
}

// The fuzz target's seeds (capture/testdata/ffv1_fuzz/*.ffv1, which CI's fuzzing starts from):
// libavcodec encodings of Content() over both coders, that decode whole both ways, so that the
// fuzzer begins inside the slice decoders rather than the configuration parser.
// LABIAL_WRITE_FFV1_SEEDS=1 writes them anew from this machine's libavcodec.
TEST(Ffv1FuzzSeeds, DecodeWholeBothWays) {
  const std::filesystem::path dir = testing::SourceDir() / "capture/testdata/ffv1_fuzz";
  if (std::getenv("LABIAL_WRITE_FFV1_SEEDS") != nullptr) {
    std::filesystem::create_directories(dir);
    struct Seed {
      const char* name;
      AVPixelFormat format;
      const char* coder;
      int context, slices, gop;
      bool portable, crc;  // without CRCs, mutated slices are decoded, not refused
    };
    for (const Seed& seed : {
             Seed{"rice_gray", AV_PIX_FMT_GRAY8, "rice", 0, 4, 1, false, false},
             Seed{"rice_yuv420p_context1_gop2_portable", AV_PIX_FMT_YUV420P, "rice", 1, 1, 2, true,
                  false},
             Seed{"range_def_gray_gop2", AV_PIX_FMT_GRAY8, "range_def", 0, 4, 2, false, false},
             Seed{"range_tab_yuv420p_context1_crc", AV_PIX_FMT_YUV420P, "range_tab", 1, 1, 1, false,
                  true},
         }) {
      EncodeOptions options;
      options.format = seed.format;
      options.coder = seed.coder;
      options.context = seed.context;
      options.slices = seed.slices;
      options.gop = seed.gop;
      options.slice_crc = seed.crc;
      const Encoded e = Encode(Frames(3, cv::Size(32, 24)), options);
      ASSERT_TRUE(e.opened) << seed.name;
      WriteFileAtomically(dir / (std::string(seed.name) + ".ffv1"), FuzzInput(e, seed.portable));
    }
  }
  int seeds = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".ffv1") continue;
    SCOPED_TRACE(entry.path().string());
    ++seeds;
    const std::string input = ReadFile(entry.path());
    ASSERT_GE(input.size(), 4u);
    const auto* data = reinterpret_cast<const std::uint8_t*>(input.data());
    const int width = 1 + data[0] % 64, height = 1 + data[1] % 64;
    const std::size_t record = data[2] + 256u * (data[3] % 4);
    ASSERT_LE(4 + record, input.size());
    std::string why;
    auto native = Ffv1LumaDecoder::Create(data + 4, record, width, height, &why);
    auto portable = Ffv1LumaDecoder::Create(data + 4, record, width, height, &why);
    ASSERT_NE(native, nullptr) << why;
    ASSERT_NE(portable, nullptr) << why;
    portable->set_bit_instructions(false);
    int packets = 0;
    for (std::size_t at = 4 + record; at + 2 <= input.size();) {
      const std::size_t length = data[at] + 256u * data[at + 1];
      at += 2;
      ASSERT_LE(at + length, input.size());
      cv::Mat a(height, width, CV_8UC1), b(height, width, CV_8UC1);
      std::string error;
      ASSERT_TRUE(native->Decode(data + at, length, a.data, width, &error)) << error;
      ASSERT_TRUE(portable->Decode(data + at, length, b.data, width, &error)) << error;
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0) << "packet " << packets;
      at += length;
      ++packets;
    }
    EXPECT_EQ(packets, 3);
  }
  EXPECT_EQ(seeds, 4);
}

TEST(Ffv1LumaDecoder, DamagedSliceIsAnError) {
  for (const char* coder : {"rice", "range_def"}) {
    EncodeOptions options;
    options.coder = coder;
    Encoded e = SmallEncoded(options);
    auto decoder = Native(e);
    ASSERT_NE(decoder, nullptr);
    std::vector<std::uint8_t> damaged = e.packets[1];
    damaged[damaged.size() / 2] ^= 0x10;
    cv::Mat luma(48, 64, CV_8UC1);
    std::string error;
    ASSERT_TRUE(decoder->Decode(e.packets[0].data(), e.packets[0].size(), luma.data, 64, &error));
    EXPECT_FALSE(decoder->Decode(damaged.data(), damaged.size(), luma.data, 64, &error)) << coder;
    EXPECT_THAT(error, HasSubstr("CRC mismatch"));
    // The frames after it are key frames: they decode.
    EXPECT_TRUE(decoder->Decode(e.packets[2].data(), e.packets[2].size(), luma.data, 64, &error))
        << error;
  }
}

TEST(Ffv1LumaDecoder, TruncatedOrEmptyPacketIsAnError) {
  for (const bool crc : {true, false}) {
    EncodeOptions options;
    options.slice_crc = crc;
    Encoded e = SmallEncoded(options);
    auto decoder = Native(e);
    ASSERT_NE(decoder, nullptr);
    cv::Mat luma(48, 64, CV_8UC1);
    std::string error;
    const std::vector<std::uint8_t>& p = e.packets[0];
    for (const std::size_t keep : {p.size() - 1, p.size() / 2, std::size_t{3}, std::size_t{0}}) {
      error.clear();
      EXPECT_FALSE(decoder->Decode(p.data(), keep, luma.data, 64, &error)) << keep;
      EXPECT_FALSE(error.empty());
    }
    EXPECT_TRUE(decoder->Decode(p.data(), p.size(), luma.data, 64, &error)) << error;
  }
}

// A non-key frame needs the frame before it: alone (or after a Reset) it is an error.
TEST(Ffv1LumaDecoder, NonKeyFrameWithoutItsPredecessorIsAnError) {
  EncodeOptions options;
  options.gop = 3;
  Encoded e = SmallEncoded(options);
  auto decoder = Native(e);
  ASSERT_NE(decoder, nullptr);
  cv::Mat luma(48, 64, CV_8UC1);
  std::string error;
  EXPECT_FALSE(decoder->Decode(e.packets[1].data(), e.packets[1].size(), luma.data, 64, &error));
  EXPECT_THAT(error, HasSubstr("non-key frame"));
  ASSERT_TRUE(decoder->Decode(e.packets[0].data(), e.packets[0].size(), luma.data, 64, &error));
  decoder->Reset();
  EXPECT_FALSE(decoder->Decode(e.packets[1].data(), e.packets[1].size(), luma.data, 64, &error));
}

TEST(Ffv1LumaDecoder, OtherVersionsAndRgbAreUnsupported) {
  std::string why;
  EncodeOptions v1;
  v1.level = 1;
  v1.slice_crc = false;
  v1.slices = 0;
  EXPECT_EQ(Native(SmallEncoded(v1), &why), nullptr);
  EXPECT_THAT(why, HasSubstr("version"));
  EncodeOptions rgb;
  rgb.format = AV_PIX_FMT_BGR0;
  EXPECT_EQ(Native(SmallEncoded(rgb), &why), nullptr);
  EXPECT_THAT(why, HasSubstr("colorspace 1"));
  std::vector<std::uint8_t> broken = SmallEncoded().extradata;
  broken[broken.size() / 2] ^= 1;
  EXPECT_EQ(Ffv1LumaDecoder::Create(broken.data(), broken.size(), 64, 48, &why), nullptr);
  EXPECT_THAT(why, HasSubstr("CRC"));
}

// Muxes encoded packets into a Matroska file, as a recording would hold them.
void WriteMkv(const std::filesystem::path& path, const Encoded& e, AVPixelFormat format) {
  AVFormatContext* mux = nullptr;
  ASSERT_GE(avformat_alloc_output_context2(&mux, nullptr, nullptr, path.c_str()), 0);
  AVStream* stream = avformat_new_stream(mux, nullptr);
  stream->codecpar->codec_type = AVMEDIA_TYPE_VIDEO;
  stream->codecpar->codec_id = AV_CODEC_ID_FFV1;
  stream->codecpar->width = e.width;
  stream->codecpar->height = e.height;
  stream->codecpar->format = format;
  if (!e.extradata.empty()) {
    stream->codecpar->extradata =
        static_cast<std::uint8_t*>(av_mallocz(e.extradata.size() + AV_INPUT_BUFFER_PADDING_SIZE));
    std::memcpy(stream->codecpar->extradata, e.extradata.data(), e.extradata.size());
    stream->codecpar->extradata_size = static_cast<int>(e.extradata.size());
  }
  stream->time_base = AVRational{1, 120};
  ASSERT_GE(avio_open(&mux->pb, path.c_str(), AVIO_FLAG_WRITE), 0);
  ASSERT_GE(avformat_write_header(mux, nullptr), 0);
  AVPacket* packet = av_packet_alloc();
  for (std::size_t i = 0; i < e.packets.size(); ++i) {
    ASSERT_EQ(av_new_packet(packet, static_cast<int>(e.packets[i].size())), 0);
    std::memcpy(packet->data, e.packets[i].data(), e.packets[i].size());
    packet->pts = packet->dts = static_cast<std::int64_t>(i);
    av_packet_rescale_ts(packet, AVRational{1, 120}, stream->time_base);
    packet->duration = av_rescale_q(1, AVRational{1, 120}, stream->time_base);
    packet->flags |= AV_PKT_FLAG_KEY;
    ASSERT_GE(av_interleaved_write_frame(mux, packet), 0);
  }
  av_packet_free(&packet);
  ASSERT_GE(av_write_trailer(mux), 0);
  avio_closep(&mux->pb);
  avformat_free_context(mux);
}

std::vector<cv::Mat> ReadAll(const std::filesystem::path& path, bool native) {
  VideoReaderOptions options;
  options.ffv1_decoding = native ? Ffv1Decoding::kNative : Ffv1Decoding::kLibavcodec;
  VideoReader reader(path, options);
  EXPECT_EQ(reader.native_decoder(), native);
  std::vector<cv::Mat> frames;
  cv::Mat frame;
  while (reader.Read(&frame)) frames.push_back(frame);
  return frames;
}

void ExpectSameFrames(const std::vector<cv::Mat>& a, const std::vector<cv::Mat>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].size(), b[i].size()) << i;
    ASSERT_EQ(a[i].type(), b[i].type()) << i;
    EXPECT_EQ(cv::norm(a[i], b[i], cv::NORM_INF), 0) << "frame " << i;
  }
}

cv::Mat ColourContent(int i, cv::Size size) {
  cv::Mat grey = Content(i, size), colour;
  cv::cvtColor(grey, colour, cv::COLOR_GRAY2BGR);
  cv::circle(colour, cv::Point(size.width / 3, size.height / 4 + i), 6, cv::Scalar(30, 140, 220),
             cv::FILLED, cv::LINE_AA);
  return colour;
}

// Ffv1Writer's recordings (grey; YUV 4:2:0, limited range: the luma stretched), every frame a
// key frame or not: VideoReader's grey through labial's decoder is libavcodec's, bit for bit.
TEST(VideoReaderNativeFfv1, GreyIsLibavcodecsForFfv1WritersRecordings) {
  for (const bool yuv : {false, true}) {
    for (const int gop : {1, 5}) {
      testing::TempDir dir;
      const auto path = dir / "rec.mkv";
      Ffv1WriterOptions options;
      options.yuv420 = yuv;
      options.gop = gop;
      options.slices = 6;
      {
        Ffv1Writer writer(path, options);
        for (int i = 0; i < 11; ++i) {
          const cv::Mat colour = ColourContent(i, cv::Size(96, 64));
          if (yuv) {
            writer.Write(colour);
          } else {
            cv::Mat grey;
            cv::cvtColor(colour, grey, cv::COLOR_BGR2GRAY);
            writer.Write(grey);
          }
        }
        writer.Close();
      }
      SCOPED_TRACE(::testing::Message() << (yuv ? "yuv420p" : "gray") << " gop " << gop);
      VideoReaderOptions native_options;
      native_options.ffv1_decoding = Ffv1Decoding::kNative;
      VideoReader reader(path, native_options);
      EXPECT_TRUE(reader.native_decoder());
      EXPECT_EQ(reader.codec_name(), "ffv1 (labial luma decoder)");
      EXPECT_EQ(reader.threads(), 1);
      EXPECT_EQ(reader.thread_kind(), "none");
      VideoReaderOptions libav;
      libav.ffv1_decoding = Ffv1Decoding::kLibavcodec;
      EXPECT_EQ(VideoReader(path, libav).codec_name(), "ffv1");
      const std::vector<cv::Mat> native = ReadAll(path, true);
      ExpectSameFrames(native, ReadAll(path, false));
      ASSERT_EQ(native.size(), 11u);
      // Not a constant image: the stretch and the content took part.
      double low = 0, high = 0;
      cv::minMaxLoc(native[3], &low, &high);
      EXPECT_LT(low, 30);
      EXPECT_GT(high, 220);
      // Seeking back (the contexts are reset, decoding restarts at the key frame).
      cv::Mat frame;
      for (const std::int64_t index : {7, 2, 9}) {
        reader.Seek(index);
        ASSERT_TRUE(reader.Read(&frame));
        EXPECT_EQ(cv::norm(frame, native[static_cast<std::size_t>(index)], cv::NORM_INF), 0)
            << index;
      }
    }
  }
}

// What Ffv1Writer really writes (FFmpeg 5.1's FFV1 encoder without a `coder` option): Golomb-Rice,
// version 3, slice CRCs.
TEST(VideoReaderNativeFfv1, Ffv1WriterWritesGolombRiceVersion3WithCrcs) {
  testing::TempDir dir;
  const auto path = dir / "rec.mkv";
  {
    Ffv1Writer writer(path, Ffv1WriterOptions());
    writer.Write(Content(0, cv::Size(64, 48)));
    writer.Close();
  }
  AVFormatContext* format = nullptr;
  ASSERT_EQ(avformat_open_input(&format, path.c_str(), nullptr, nullptr), 0);
  ASSERT_GE(avformat_find_stream_info(format, nullptr), 0);
  const AVCodecParameters* par = format->streams[0]->codecpar;
  std::string why;
  auto decoder = Ffv1LumaDecoder::Create(
      par->extradata, static_cast<std::size_t>(par->extradata_size), par->width, par->height, &why);
  avformat_close_input(&format);
  ASSERT_NE(decoder, nullptr) << why;
  EXPECT_EQ(decoder->config().version, 3);
  EXPECT_EQ(decoder->config().coder, 0);
  EXPECT_EQ(decoder->config().ec, 1);
  EXPECT_FALSE(decoder->config().chroma_planes);
}

// A byte flipped inside frame 3's packet: the frames before it decode, then a DataError names the
// file, the frame and the CRC mismatch (libavcodec would conceal the slice).
TEST(VideoReaderNativeFfv1, DamagedFrameIsADataErrorNamingFileFrameAndSlice) {
  testing::TempDir dir;
  const auto path = dir / "rec.mkv";
  {
    Ffv1Writer writer(path, Ffv1WriterOptions());
    for (int i = 0; i < 6; ++i) writer.Write(Content(i, cv::Size(64, 48)));
    writer.Close();
  }
  std::int64_t pos = -1, size = 0;
  {
    AVFormatContext* format = nullptr;
    ASSERT_EQ(avformat_open_input(&format, path.c_str(), nullptr, nullptr), 0);
    AVPacket* packet = av_packet_alloc();
    for (int i = 0; i <= 3 && av_read_frame(format, packet) >= 0; ++i) {
      pos = packet->pos;
      size = packet->size;
      av_packet_unref(packet);
    }
    av_packet_free(&packet);
    avformat_close_input(&format);
  }
  ASSERT_GT(pos, 0);
  std::string bytes = ReadFile(path);
  bytes[static_cast<std::size_t>(pos + size / 2)] ^= 0x20;
  WriteFileAtomically(path, bytes);
  VideoReaderOptions options;
  options.ffv1_decoding = Ffv1Decoding::kNative;
  VideoReader reader(path, options);
  ASSERT_TRUE(reader.native_decoder());
  cv::Mat frame;
  int good = 0;
  try {
    while (reader.Read(&frame)) ++good;
    ADD_FAILURE() << "no error after " << good << " frames";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.place(), "frame 3");
    EXPECT_THAT(e.what(), HasSubstr("CRC mismatch"));
  }
  EXPECT_EQ(good, 3);
}

// FFV1 version 1 (no configuration record) and RGB: libavcodec decodes them, as before.
TEST(VideoReaderNativeFfv1, UnsupportedConfigurationsFallBackToLibavcodec) {
  testing::TempDir dir;
  const std::vector<cv::Mat> frames = Frames(4, cv::Size(64, 48));
  EncodeOptions v1;
  v1.level = 1;
  v1.slices = 0;
  v1.slice_crc = false;
  const Encoded e = Encode(frames, v1);
  ASSERT_TRUE(e.opened);
  const auto v1_path = dir / "v1.mkv";
  WriteMkv(v1_path, e, AV_PIX_FMT_GRAY8);
  {
    VideoReader reader(v1_path);
    EXPECT_FALSE(reader.native_decoder());
    EXPECT_EQ(reader.codec_name(), "ffv1");
  }
  const std::vector<cv::Mat> grey = ReadAll(v1_path, false);
  ExpectSameFrames(grey, frames);
  const auto rgb_path = dir / "bgr0.mkv";
  {
    Ffv1Writer writer(rgb_path, Ffv1WriterOptions());
    for (int i = 0; i < 3; ++i) writer.Write(ColourContent(i, cv::Size(64, 48)));
    writer.Close();
  }
  VideoReader reader(rgb_path);
  EXPECT_FALSE(reader.native_decoder());
  cv::Mat frame, expected;
  ASSERT_TRUE(reader.Read(&frame));
  cv::cvtColor(ColourContent(0, cv::Size(64, 48)), expected, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::norm(frame, expected, cv::NORM_INF), 0);
}

// By default labial's decoder reads every FFV1 v3 recording it supports, range coded or
// Golomb-Rice, grey or YUV: the same frames as libavcodec's.
TEST(VideoReaderNativeFfv1, DefaultTakesLabialsDecoderWhereItSupportsTheStream) {
  for (const bool range : {false, true}) {
    for (const bool yuv : {false, true}) {
      SCOPED_TRACE(::testing::Message() << (range ? "range" : "rice") << (yuv ? " yuv" : " grey"));
      testing::TempDir dir;
      const auto path = dir / "rec.mkv";
      Ffv1WriterOptions options;
      options.range_coder = range;
      options.yuv420 = yuv;
      {
        Ffv1Writer writer(path, options);
        for (int i = 0; i < 4; ++i) {
          writer.Write(yuv ? ColourContent(i, cv::Size(64, 48)) : Content(i, cv::Size(64, 48)));
        }
        writer.Close();
      }
      VideoReader reader(path);
      EXPECT_TRUE(reader.native_decoder());
      EXPECT_EQ(reader.codec_name(), "ffv1 (labial luma decoder)");
      const std::vector<cv::Mat> native = ReadAll(path, true);
      ExpectSameFrames(native, ReadAll(path, false));
      if (!yuv) ExpectSameFrames(native, Frames(4, cv::Size(64, 48)));
    }
  }
}

}  // namespace
}  // namespace labial::capture
