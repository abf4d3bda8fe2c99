#include "pipeline/audio_mux.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "core/error.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/channel_layout.h>
}

namespace labial::pipeline {
namespace {

namespace fs = std::filesystem;

std::string AvError(int code) {
  char buffer[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, buffer, sizeof(buffer));
  return buffer;
}

struct InputCloser {
  void operator()(AVFormatContext* c) const { avformat_close_input(&c); }
};
struct OutputCloser {
  void operator()(AVFormatContext* c) const {
    if (c->pb != nullptr && !(c->oformat->flags & AVFMT_NOFILE)) avio_closep(&c->pb);
    avformat_free_context(c);
  }
};
struct CodecCloser {
  void operator()(AVCodecContext* c) const { avcodec_free_context(&c); }
};
struct PacketFreer {
  void operator()(AVPacket* p) const { av_packet_free(&p); }
};
struct FrameFreer {
  void operator()(AVFrame* f) const { av_frame_free(&f); }
};

// The state of one muxing: the copied video stream and the audio encoder.
class Muxer {
 public:
  Muxer(const fs::path& video_in, const SpeechAudio& audio, double audio_start_s,
        const fs::path& out, const fs::path& name)
      : audio_(audio), name_(name) {
    OpenInput(video_in);
    OpenOutput(out);
    // Sample 0 of the audio is at audio_start_s: drop what lies before the video's first frame,
    // lead with silence when the audio starts later.
    const auto offset = static_cast<long>(std::lround(audio_start_s * audio.sample_rate));
    next_sample_ = -offset;
  }

  void Run() {
    std::unique_ptr<AVPacket, PacketFreer> packet(av_packet_alloc());
    for (;;) {
      const int read = av_read_frame(input_.get(), packet.get());
      if (read == AVERROR_EOF) break;
      Check(read, "cannot read the video");
      if (packet->stream_index != video_index_) {
        av_packet_unref(packet.get());
        continue;
      }
      const AVRational in_tb = input_->streams[video_index_]->time_base;
      const int64_t pts = packet->pts != AV_NOPTS_VALUE ? packet->pts : packet->dts;
      const double t = pts == AV_NOPTS_VALUE ? 0.0 : static_cast<double>(pts) * av_q2d(in_tb);
      EncodeAudioUntil(t);
      av_packet_rescale_ts(packet.get(), in_tb, video_out_->time_base);
      packet->stream_index = video_out_->index;
      packet->pos = -1;
      Check(av_interleaved_write_frame(output_.get(), packet.get()), "cannot write video");
    }
    EncodeAudioUntil(1e300);
    Check(avcodec_send_frame(encoder_.get(), nullptr), "cannot flush the audio encoder");
    DrainEncoder();
    Check(av_write_trailer(output_.get()), "cannot finish the file");
  }

 private:
  void Check(int code, const char* what) const {
    if (code < 0) throw DataError(name_, "", fmt::format("{}: {}", what, AvError(code)));
  }

  void OpenInput(const fs::path& video_in) {
    AVFormatContext* in = nullptr;
    Check(avformat_open_input(&in, video_in.c_str(), nullptr, nullptr), "cannot open the video");
    input_.reset(in);
    Check(avformat_find_stream_info(in, nullptr), "cannot read the video's streams");
    video_index_ = av_find_best_stream(in, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
    Check(video_index_, "no video stream");
  }

  void OpenOutput(const fs::path& out) {
    AVFormatContext* raw = nullptr;
    const std::string format = out.extension() == ".mkv" ? "matroska" : "webm";
    Check(avformat_alloc_output_context2(&raw, nullptr, format.c_str(), out.c_str()),
          "cannot make the container");
    output_.reset(raw);

    video_out_ = avformat_new_stream(raw, nullptr);
    if (video_out_ == nullptr) Check(AVERROR(ENOMEM), "cannot add the video stream");
    const AVStream* video_in = input_->streams[video_index_];
    Check(avcodec_parameters_copy(video_out_->codecpar, video_in->codecpar),
          "cannot copy the video stream");
    video_out_->codecpar->codec_tag = 0;
    video_out_->time_base = video_in->time_base;
    video_out_->avg_frame_rate = video_in->avg_frame_rate;

    OpenEncoder(raw);
    Check(avio_open(&raw->pb, out.c_str(), AVIO_FLAG_WRITE), "cannot open for writing");
    Check(avformat_write_header(raw, nullptr), "cannot write the header");
  }

  void OpenEncoder(AVFormatContext* raw) {
    const AVCodec* codec = avcodec_find_encoder_by_name("libvorbis");
    if (codec == nullptr) codec = avcodec_find_encoder(AV_CODEC_ID_VORBIS);
    if (codec == nullptr) {
      throw DataError(name_, "", "this FFmpeg has no Vorbis encoder (libvorbis)");
    }
    encoder_.reset(avcodec_alloc_context3(codec));
    AVCodecContext* enc = encoder_.get();
    enc->sample_rate = audio_.sample_rate;
    enc->sample_fmt = AV_SAMPLE_FMT_FLTP;
    av_channel_layout_default(&enc->ch_layout, 1);
    enc->time_base = AVRational{1, audio_.sample_rate};
    enc->bit_rate = 64000;
    enc->strict_std_compliance = FF_COMPLIANCE_EXPERIMENTAL;  // the native encoder, if the only one
    if (raw->oformat->flags & AVFMT_GLOBALHEADER) enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    Check(avcodec_open2(enc, codec, nullptr), "cannot open the Vorbis encoder");
    audio_out_ = avformat_new_stream(raw, nullptr);
    if (audio_out_ == nullptr) Check(AVERROR(ENOMEM), "cannot add the audio stream");
    Check(avcodec_parameters_from_context(audio_out_->codecpar, enc),
          "cannot describe the audio stream");
    audio_out_->time_base = enc->time_base;
    frame_size_ = enc->frame_size > 0 ? enc->frame_size : 1024;
    frame_.reset(av_frame_alloc());
    packet_.reset(av_packet_alloc());
  }

  // Encodes audio frames until the audio clock reaches t (video time, s) or the audio ends.
  void EncodeAudioUntil(double t) {
    const auto total = static_cast<long>(audio_.samples.size());
    while (next_sample_ < total && static_cast<double>(written_) / audio_.sample_rate <= t) {
      const long count = std::min<long>(frame_size_, total - next_sample_);
      AVFrame* frame = frame_.get();
      av_frame_unref(frame);
      frame->nb_samples = static_cast<int>(count);
      frame->format = AV_SAMPLE_FMT_FLTP;
      frame->sample_rate = audio_.sample_rate;
      Check(av_channel_layout_copy(&frame->ch_layout, &encoder_->ch_layout),
            "cannot set the audio layout");
      Check(av_frame_get_buffer(frame, 0), "cannot allocate an audio frame");
      auto* data = reinterpret_cast<float*>(frame->data[0]);
      for (long k = 0; k < count; ++k) {
        const long s = next_sample_ + k;
        data[k] = s >= 0
                      ? static_cast<float>(audio_.samples[static_cast<std::size_t>(s)]) / 32768.0f
                      : 0.0f;
      }
      frame->pts = written_;
      next_sample_ += count;
      written_ += count;
      Check(avcodec_send_frame(encoder_.get(), frame), "cannot encode audio");
      DrainEncoder();
    }
  }

  void DrainEncoder() {
    for (;;) {
      const int got = avcodec_receive_packet(encoder_.get(), packet_.get());
      if (got == AVERROR(EAGAIN) || got == AVERROR_EOF) return;
      Check(got, "cannot encode audio");
      av_packet_rescale_ts(packet_.get(), encoder_->time_base, audio_out_->time_base);
      packet_->stream_index = audio_out_->index;
      Check(av_interleaved_write_frame(output_.get(), packet_.get()), "cannot write audio");
    }
  }

  const SpeechAudio& audio_;
  fs::path name_;
  std::unique_ptr<AVFormatContext, InputCloser> input_;
  std::unique_ptr<AVFormatContext, OutputCloser> output_;
  std::unique_ptr<AVCodecContext, CodecCloser> encoder_;
  std::unique_ptr<AVFrame, FrameFreer> frame_;
  std::unique_ptr<AVPacket, PacketFreer> packet_;
  int video_index_ = -1;
  AVStream* video_out_ = nullptr;
  AVStream* audio_out_ = nullptr;
  int frame_size_ = 1024;
  long next_sample_ = 0;  // index of the next audio sample to encode (negative: silence first)
  long written_ = 0;      // samples encoded
};

}  // namespace

void MuxAudio(const fs::path& video_in, const SpeechAudio& audio, double audio_start_s,
              const fs::path& out, const fs::path& name) {
  if (audio.samples.empty() || audio.sample_rate <= 0) {
    throw UsageError(fmt::format("{}: no audio to add to the video", name.string()));
  }
  const fs::path ext = out.extension();
  if (ext != ".webm" && ext != ".mkv") {
    throw UsageError(fmt::format("{}: a video with sound is .webm or .mkv (got '{}')",
                                 name.string(), ext.string()));
  }
  Muxer muxer(video_in, audio, audio_start_s, out, name);
  muxer.Run();
}

}  // namespace labial::pipeline
