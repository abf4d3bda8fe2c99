// The lip animation with the speech: libavformat reads the written file back and finds the
// copied video and a Vorbis audio stream whose duration is the speech's.
#include "pipeline/lip_animation.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/testing/testing.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

namespace labial::pipeline {
namespace {

ParamTracks Sweep(double rate, int frames) {
  ParamTracks p;
  p.rate_hz = rate;
  p.values.resize(frames, 4);
  for (int f = 0; f < frames; ++f) {
    const double t = f / rate;
    p.values.row(f) << 8.0 + 8.0 * std::sin(6.0 * t), 2.0 * std::sin(3.0 * t),
        -3.0 * std::sin(3.0 * t), 4.0 * std::sin(5.0 * t);
  }
  return p;
}

// A 440 Hz tone of `seconds` at 22050 Hz.
SpeechAudio Tone(double seconds) {
  SpeechAudio audio;
  audio.sample_rate = 22050;
  audio.samples.resize(static_cast<std::size_t>(seconds * audio.sample_rate));
  for (std::size_t k = 0; k < audio.samples.size(); ++k) {
    audio.samples[k] = static_cast<std::int16_t>(
        8000.0 * std::sin(2.0 * M_PI * 440.0 * static_cast<double>(k) / audio.sample_rate));
  }
  return audio;
}

struct StreamInfo {
  bool found = false;
  AVCodecID codec = AV_CODEC_ID_NONE;
  int sample_rate = 0;
  long packets = 0;
  long decoded_samples = 0;  // audio: every packet decoded
  long first_loud = -1;      // audio: the first decoded sample above a quarter of full scale / 2
};

// Reads every packet of the file, decoding the audio.
std::pair<StreamInfo, StreamInfo> ReadStreams(const std::filesystem::path& path) {
  AVFormatContext* raw = nullptr;
  EXPECT_EQ(avformat_open_input(&raw, path.c_str(), nullptr, nullptr), 0);
  std::unique_ptr<AVFormatContext, void (*)(AVFormatContext*)> in(
      raw, [](AVFormatContext* c) { avformat_close_input(&c); });
  EXPECT_GE(avformat_find_stream_info(raw, nullptr), 0);
  StreamInfo video, audio;
  AVCodecContext* decoder = nullptr;
  for (unsigned i = 0; i < raw->nb_streams; ++i) {
    const AVCodecParameters* par = raw->streams[i]->codecpar;
    StreamInfo& s = par->codec_type == AVMEDIA_TYPE_AUDIO ? audio : video;
    s.found = true;
    s.codec = par->codec_id;
    s.sample_rate = par->sample_rate;
    if (par->codec_type == AVMEDIA_TYPE_AUDIO) {
      decoder = avcodec_alloc_context3(avcodec_find_decoder(par->codec_id));
      avcodec_parameters_to_context(decoder, par);
      EXPECT_EQ(avcodec_open2(decoder, avcodec_find_decoder(par->codec_id), nullptr), 0);
    }
  }
  AVPacket* packet = av_packet_alloc();
  AVFrame* frame = av_frame_alloc();
  auto drain = [&] {
    while (avcodec_receive_frame(decoder, frame) == 0) {
      const auto* x = reinterpret_cast<const float*>(frame->data[0]);  // planar float
      for (int k = 0; k < frame->nb_samples && audio.first_loud < 0; ++k) {
        if (std::abs(x[k]) > 0.12f) audio.first_loud = audio.decoded_samples + k;
      }
      audio.decoded_samples += frame->nb_samples;
    }
  };
  while (av_read_frame(raw, packet) >= 0) {
    const bool is_audio =
        raw->streams[packet->stream_index]->codecpar->codec_type == AVMEDIA_TYPE_AUDIO;
    (is_audio ? audio : video).packets += 1;
    if (is_audio) {
      EXPECT_EQ(avcodec_send_packet(decoder, packet), 0);
      drain();
    }
    av_packet_unref(packet);
  }
  if (decoder != nullptr) {
    avcodec_send_packet(decoder, nullptr);
    drain();
    avcodec_free_context(&decoder);
  }
  av_frame_free(&frame);
  av_packet_free(&packet);
  return {video, audio};
}

TEST(LipAnimation, CarriesTheSpeechAsAVorbisStreamOfItsDuration) {
  testing::TempDir dir;
  const auto path = dir / "lips.webm";
  const SpeechAudio audio = Tone(2.0);
  WriteLipAnimation(path, {{"synthesised", Sweep(120.0, 241)}}, {{0.0, 1.0, "a"}}, {}, &audio);
  const auto [video, sound] = ReadStreams(path);
  ASSERT_TRUE(video.found);
  EXPECT_EQ(video.codec, AV_CODEC_ID_VP8);
  ASSERT_TRUE(sound.found);
  EXPECT_EQ(sound.codec, AV_CODEC_ID_VORBIS);
  EXPECT_EQ(sound.sample_rate, 22050);
  // Every sample decodes back (Vorbis pads the last block: at most 20 ms more).
  EXPECT_GE(sound.decoded_samples, static_cast<long>(audio.samples.size()));
  EXPECT_NEAR(static_cast<double>(sound.decoded_samples) / 22050, audio.duration_s(), 0.02);
  EXPECT_EQ(video.packets, 61);  // 2 s at 30 fps, both ends
  // Only the video is left in the folder.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            1);
}

TEST(LipAnimation, MatroskaToo) {
  testing::TempDir dir;
  const SpeechAudio audio = Tone(1.0);
  WriteLipAnimation(dir / "lips.mkv", {{"synthesised", Sweep(120.0, 121)}}, {}, {}, &audio);
  const auto [video, sound] = ReadStreams(dir / "lips.mkv");
  ASSERT_TRUE(sound.found);
  EXPECT_NEAR(static_cast<double>(sound.decoded_samples) / 22050, 1.0, 0.02);
}

TEST(LipAnimation, TheSoundStartsWhereTheTracksPutIt) {
  testing::TempDir dir;
  // Silence, then the tone from 1 s on the tracks' clock; the tracks start at 0.5 s, so the tone
  // is 0.5 s into the video.
  SpeechAudio audio = Tone(2.0);
  std::fill(audio.samples.begin(), audio.samples.begin() + 22050, std::int16_t{0});
  ParamTracks tracks = Sweep(120.0, 121);
  tracks.start_s = 0.5;
  WriteLipAnimation(dir / "lips.webm", {{"synthesised", tracks}}, {}, {}, &audio);
  const auto [video, sound] = ReadStreams(dir / "lips.webm");
  ASSERT_GE(sound.first_loud, 0);
  EXPECT_NEAR(static_cast<double>(sound.first_loud) / 22050, 0.5, 0.003);
}

TEST(LipAnimation, SoundInAnotherContainerIsAUsageError) {
  testing::TempDir dir;
  const SpeechAudio audio = Tone(1.0);
  EXPECT_THROW(
      WriteLipAnimation(dir / "lips.avi", {{"synthesised", Sweep(120.0, 121)}}, {}, {}, &audio),
      UsageError);
  EXPECT_FALSE(std::filesystem::exists(dir / "lips.avi"));
}

}  // namespace
}  // namespace labial::pipeline
