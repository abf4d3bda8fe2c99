#include "capture/video.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>
}

#include "core/atomic_file.h"
#include "core/error.h"

namespace labial::capture {
namespace {

constexpr const char* kDamaged = "cannot decode this video frame (truncated or damaged video)";

std::string AvError(int code) {
  std::array<char, AV_ERROR_MAX_STRING_SIZE> buffer{};
  av_strerror(code, buffer.data(), buffer.size());
  return buffer.data();
}

double Rational(AVRational r) { return r.den != 0 ? static_cast<double>(r.num) / r.den : 0.0; }

// How a decoded pixel format becomes a grey image.
enum class GreyPath {
  kLuma,         // plane 0 is full-range 8-bit luma (or grey): copy it
  kLimitedLuma,  // plane 0 is limited-range luma: stretch 16..235 to 0..255
  kPacked,       // packed 8-bit RGB: one cv::cvtColor
  kSwscale,      // anything else: swscale to BGR24, then cv::cvtColor
};

bool IsLimitedRangeYuv(AVPixelFormat f) {
  switch (f) {
    case AV_PIX_FMT_YUV420P:
    case AV_PIX_FMT_YUV422P:
    case AV_PIX_FMT_YUV444P:
    case AV_PIX_FMT_YUV440P:
    case AV_PIX_FMT_YUV411P:
    case AV_PIX_FMT_YUV410P:
    case AV_PIX_FMT_YUVA420P:
    case AV_PIX_FMT_YUVA422P:
    case AV_PIX_FMT_YUVA444P:
    case AV_PIX_FMT_NV12:
    case AV_PIX_FMT_NV21:
    case AV_PIX_FMT_NV16:
    case AV_PIX_FMT_NV24:
      return true;
    default:
      return false;
  }
}

bool IsFullRangeYuvOrGrey(AVPixelFormat f) {
  switch (f) {
    case AV_PIX_FMT_GRAY8:
    case AV_PIX_FMT_YUVJ420P:
    case AV_PIX_FMT_YUVJ422P:
    case AV_PIX_FMT_YUVJ444P:
    case AV_PIX_FMT_YUVJ440P:
    case AV_PIX_FMT_YUVJ411P:
      return true;
    default:
      return false;
  }
}

// cv::cvtColor codes from a packed 8-bit RGB format to grey and to BGR; nullopt otherwise.
std::optional<std::pair<int, int>> PackedCodes(AVPixelFormat f) {
  switch (f) {
    case AV_PIX_FMT_BGRA:
    case AV_PIX_FMT_BGR0:
      return std::pair{cv::COLOR_BGRA2GRAY, cv::COLOR_BGRA2BGR};
    case AV_PIX_FMT_RGBA:
    case AV_PIX_FMT_RGB0:
      return std::pair{cv::COLOR_RGBA2GRAY, cv::COLOR_RGBA2BGR};
    case AV_PIX_FMT_BGR24:
      return std::pair{cv::COLOR_BGR2GRAY, -1};
    case AV_PIX_FMT_RGB24:
      return std::pair{cv::COLOR_RGB2GRAY, cv::COLOR_RGB2BGR};
    default:
      return std::nullopt;
  }
}

int PackedChannels(AVPixelFormat f) {
  return f == AV_PIX_FMT_BGR24 || f == AV_PIX_FMT_RGB24 ? 3 : 4;
}

}  // namespace

bool VideoReaderOptions::Check() const { return threads >= 0; }

struct VideoReader::State {
  std::filesystem::path path;
  VideoReaderOptions options;
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVPacket* packet = nullptr;
  AVFrame* frame = nullptr;
  SwsContext* sws = nullptr;
  int stream = -1;
  double rate_hz = 0;
  std::int64_t num_frames = 0;
  std::int64_t next = 0;  // index of the next frame received
  bool flushing = false;  // end of the packets: the decoder is being drained
  cv::Mat stretch;        // limited-range luma -> 0..255, 256 entries
  AVPixelFormat sws_format = AV_PIX_FMT_NONE;
  int sws_width = 0, sws_height = 0;

  ~State() {
    sws_freeContext(sws);
    av_frame_free(&frame);
    av_packet_free(&packet);
    avcodec_free_context(&codec);
    avformat_close_input(&format);
  }

  [[noreturn]] void Damaged() const {
    throw DataError(path, fmt::format("frame {}", next), kDamaged);
  }

  // Receives the next decoded frame into `frame`; false at the end of the stream.
  bool Decode() {
    for (;;) {
      const int received = avcodec_receive_frame(codec, frame);
      if (received == 0) {
        if ((frame->flags & AV_FRAME_FLAG_CORRUPT) != 0 || frame->decode_error_flags != 0) {
          Damaged();
        }
        return true;
      }
      if (received == AVERROR_EOF) {
        if (next < num_frames) Damaged();  // fewer frames than the container announces
        return false;
      }
      if (received != AVERROR(EAGAIN)) Damaged();
      if (flushing) Damaged();  // the decoder wants input after the end: cannot happen
      // The decoder wants a packet of our stream; a demuxer error ends the packets (a truncated
      // file), and draining then shows whether frames are missing.
      for (;;) {
        const int read = av_read_frame(format, packet);
        if (read < 0) {
          flushing = true;
          if (avcodec_send_packet(codec, nullptr) < 0) Damaged();
          break;
        }
        if (packet->stream_index != stream) {
          av_packet_unref(packet);
          continue;
        }
        const bool corrupt = (packet->flags & AV_PKT_FLAG_CORRUPT) != 0;
        const int sent = avcodec_send_packet(codec, packet);
        av_packet_unref(packet);
        if (corrupt || sent < 0) Damaged();
        break;
      }
    }
  }

  cv::Mat Swscale(int width, int height) {
    const auto f = static_cast<AVPixelFormat>(frame->format);
    if (sws == nullptr || f != sws_format || width != sws_width || height != sws_height) {
      sws_freeContext(sws);
      // As cv::VideoCapture converts.
      sws = sws_getContext(width, height, f, width, height, AV_PIX_FMT_BGR24, SWS_BICUBIC, nullptr,
                           nullptr, nullptr);
      sws_format = f;
      sws_width = width;
      sws_height = height;
      if (sws == nullptr) {
        throw DataError(path, fmt::format("frame {}", next),
                        fmt::format("cannot convert pixel format {} to BGR",
                                    av_get_pix_fmt_name(f) ? av_get_pix_fmt_name(f) : "?"));
      }
    }
    cv::Mat bgr(height, width, CV_8UC3);
    uint8_t* dst[4] = {bgr.data, nullptr, nullptr, nullptr};
    const int dst_stride[4] = {static_cast<int>(bgr.step[0]), 0, 0, 0};
    sws_scale(sws, frame->data, frame->linesize, 0, height, dst, dst_stride);
    return bgr;
  }

  cv::Mat Convert() {
    const int width = frame->width, height = frame->height;
    const auto f = static_cast<AVPixelFormat>(frame->format);
    cv::Mat out;
    if (options.grayscale) {
      const cv::Mat plane0(height, width, CV_8UC1, frame->data[0],
                           static_cast<std::size_t>(frame->linesize[0]));
      const bool full = IsFullRangeYuvOrGrey(f) ||
                        (IsLimitedRangeYuv(f) && frame->color_range == AVCOL_RANGE_JPEG);
      if (full) {
        plane0.copyTo(out);
      } else if (IsLimitedRangeYuv(f)) {
        cv::LUT(plane0, stretch, out);
      } else if (const auto codes = PackedCodes(f)) {
        const cv::Mat packed(height, width, CV_8UC(PackedChannels(f)), frame->data[0],
                             static_cast<std::size_t>(frame->linesize[0]));
        cv::cvtColor(packed, out, codes->first);
      } else {
        cv::cvtColor(Swscale(width, height), out, cv::COLOR_BGR2GRAY);
      }
      return out;
    }
    if (f == AV_PIX_FMT_GRAY8) {
      const cv::Mat grey(height, width, CV_8UC1, frame->data[0],
                         static_cast<std::size_t>(frame->linesize[0]));
      cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
    } else if (const auto codes = PackedCodes(f)) {
      const cv::Mat packed(height, width, CV_8UC(PackedChannels(f)), frame->data[0],
                           static_cast<std::size_t>(frame->linesize[0]));
      if (codes->second < 0) {
        packed.copyTo(out);
      } else {
        cv::cvtColor(packed, out, codes->second);
      }
    } else {
      out = Swscale(width, height);
    }
    return out;
  }

  void Rewind() {
    if (av_seek_frame(format, stream,
                      format->streams[stream]->start_time == AV_NOPTS_VALUE
                          ? 0
                          : format->streams[stream]->start_time,
                      AVSEEK_FLAG_BACKWARD) < 0 &&
        avformat_seek_file(format, -1, INT64_MIN, 0, 0, 0) < 0) {
      throw DataError(path, fmt::format("frame {}", next), "cannot seek back in this video");
    }
    avcodec_flush_buffers(codec);
    flushing = false;
    next = 0;
  }
};

VideoReader::VideoReader(const std::filesystem::path& path, const VideoReaderOptions& options)
    : state_(std::make_unique<State>()) {
  if (!options.Check()) throw UsageError("invalid VideoReaderOptions");
  State& s = *state_;
  s.path = path;
  s.options = options;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw DataError(path, "", "no such video file");
  int err = avformat_open_input(&s.format, path.c_str(), nullptr, nullptr);
  if (err < 0) {
    throw DataError(path, "", "cannot open this video (unknown format?): " + AvError(err));
  }
  err = avformat_find_stream_info(s.format, nullptr);
  if (err < 0) throw DataError(path, "", "cannot read this video's streams: " + AvError(err));
  const AVCodec* decoder = nullptr;
  s.stream = av_find_best_stream(s.format, AVMEDIA_TYPE_VIDEO, -1, -1, &decoder, 0);
  if (s.stream == AVERROR_DECODER_NOT_FOUND) {
    throw DataError(path, "", "no decoder in this FFmpeg for this video's codec");
  }
  if (s.stream < 0 || decoder == nullptr) throw DataError(path, "", "no video stream in this file");
  AVStream* stream = s.format->streams[s.stream];
  s.codec = avcodec_alloc_context3(decoder);
  s.packet = av_packet_alloc();
  s.frame = av_frame_alloc();
  if (s.codec == nullptr || s.packet == nullptr || s.frame == nullptr) {
    throw DataError(path, "", "out of memory opening this video");
  }
  avcodec_parameters_to_context(s.codec, stream->codecpar);
  // Frame threads where the codec has them (FFV1 with every frame a key frame, MJPEG), else slice
  // threads; 1: decoding in the caller's thread (capture::StereoRecording gives each of its two
  // reader threads half the cores).
  s.codec->thread_count = options.threads;
  s.codec->thread_type = FF_THREAD_FRAME | FF_THREAD_SLICE;
  // Damaged data the decoder detects is an error, not concealed: a measurement must not use a
  // made-up frame. (FFmpeg 5.1's FFV1 decoder still conceals slices whose CRC fails, logging it.)
  s.codec->err_recognition |= AV_EF_CRCCHECK | AV_EF_EXPLODE;
  err = avcodec_open2(s.codec, decoder, nullptr);
  if (err < 0) throw DataError(path, "", "cannot open this video's decoder: " + AvError(err));
  s.rate_hz = Rational(av_guess_frame_rate(s.format, stream, nullptr));
  if (!(s.rate_hz > 0) || !std::isfinite(s.rate_hz)) s.rate_hz = 0;
  // cv::VideoCapture's count: the stream's, else the duration times the rate.
  s.num_frames = stream->nb_frames;
  if (s.num_frames <= 0) {
    double seconds = s.format->duration != AV_NOPTS_VALUE
                         ? static_cast<double>(s.format->duration) / AV_TIME_BASE
                         : 0.0;
    if (seconds <= 0 && stream->duration != AV_NOPTS_VALUE) {
      seconds = static_cast<double>(stream->duration) * Rational(stream->time_base);
    }
    s.num_frames = static_cast<std::int64_t>(std::floor(seconds * s.rate_hz + 0.5));
  }
  s.num_frames = std::max<std::int64_t>(s.num_frames, 0);
  s.stretch.create(1, 256, CV_8U);
  for (int v = 0; v < 256; ++v) {
    s.stretch.at<std::uint8_t>(v) =
        cv::saturate_cast<std::uint8_t>(std::lround((v - 16) * 255.0 / 219.0));
  }
}

VideoReader::~VideoReader() = default;

int VideoReader::width() const { return state_->codec->width; }
int VideoReader::height() const { return state_->codec->height; }
double VideoReader::rate_hz() const { return state_->rate_hz; }
std::int64_t VideoReader::num_frames() const { return state_->num_frames; }
std::string VideoReader::codec_name() const { return state_->codec->codec->name; }
std::string VideoReader::pixel_format() const {
  const char* name = av_get_pix_fmt_name(state_->codec->pix_fmt);
  return name ? name : "none";
}
int VideoReader::threads() const { return std::max(1, state_->codec->thread_count); }
std::string VideoReader::thread_kind() const {
  const int t = state_->codec->active_thread_type;
  if (state_->codec->thread_count <= 1 || t == 0) return "none";
  if (t == (FF_THREAD_FRAME | FF_THREAD_SLICE)) return "frame+slice";
  return t == FF_THREAD_FRAME ? "frame" : "slice";
}
std::int64_t VideoReader::next_index() const { return state_->next; }

bool VideoReader::Read(cv::Mat* image) {
  State& s = *state_;
  if (!s.Decode()) return false;
  *image = s.Convert();
  av_frame_unref(s.frame);
  ++s.next;
  return true;
}

void VideoReader::Seek(std::int64_t index) {
  State& s = *state_;
  index = std::max<std::int64_t>(index, 0);
  if (index < s.next) s.Rewind();
  while (s.next < index) {
    if (!s.Decode()) return;
    av_frame_unref(s.frame);
    ++s.next;
  }
}

bool Ffv1WriterOptions::Check() const {
  return rate_hz > 0 && std::isfinite(rate_hz) && slices >= 1 && slices <= 1024 && gop >= 1;
}

struct Ffv1Writer::State {
  std::filesystem::path path;
  Ffv1WriterOptions options;
  std::optional<AtomicFile> file;
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  std::int64_t written = 0;
  int type = -1;
  cv::Size size;
  bool header = false;
  bool closed = false;

  ~State() {
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&codec);
    if (format != nullptr) {
      if (format->pb != nullptr) avio_closep(&format->pb);
      avformat_free_context(format);
    }
  }

  [[noreturn]] void Fail(const std::string& place, const std::string& what, int err) const {
    throw DataError(path, place, what + ": " + AvError(err));
  }

  void Open(const cv::Mat& first) {
    type = first.type();
    size = first.size();
    const std::string name = path.string();
    int err = avformat_alloc_output_context2(&format, nullptr, nullptr, name.c_str());
    if (err < 0 || format == nullptr) Fail("", "no container for this file name", err);
    const AVCodec* encoder = avcodec_find_encoder(AV_CODEC_ID_FFV1);
    if (encoder == nullptr) throw DataError(path, "", "no FFV1 encoder in this FFmpeg");
    stream = avformat_new_stream(format, nullptr);
    codec = avcodec_alloc_context3(encoder);
    frame = av_frame_alloc();
    packet = av_packet_alloc();
    if (stream == nullptr || codec == nullptr || frame == nullptr || packet == nullptr) {
      throw DataError(path, "", "out of memory opening the FFV1 encoder");
    }
    codec->width = size.width;
    codec->height = size.height;
    codec->pix_fmt = type == CV_8UC1  ? AV_PIX_FMT_GRAY8
                     : options.yuv420 ? AV_PIX_FMT_YUV420P
                                      : AV_PIX_FMT_BGR0;
    if (codec->pix_fmt == AV_PIX_FMT_YUV420P) {
      if (size.width % 2 != 0 || size.height % 2 != 0) {
        throw DataError(
            path, "frame 0",
            fmt::format("YUV 4:2:0 needs an even frame size, not {}x{}", size.width, size.height));
      }
      codec->color_range = AVCOL_RANGE_MPEG;
      codec->colorspace = AVCOL_SPC_BT470BG;
      codec->color_primaries = AVCOL_PRI_BT470BG;
      codec->color_trc = AVCOL_TRC_SMPTE170M;
    }
    codec->time_base = av_inv_q(av_d2q(options.rate_hz, 1 << 20));
    codec->framerate = av_d2q(options.rate_hz, 1 << 20);
    codec->gop_size = options.gop;
    codec->thread_count = 0;
    if ((format->oformat->flags & AVFMT_GLOBALHEADER) != 0) {
      codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    }
    av_opt_set_int(codec->priv_data, "slicecrc", 1, 0);
    if (options.range_coder) av_opt_set(codec->priv_data, "coder", "range_tab", 0);
    codec->level = 3;
    codec->slices = options.slices;
    err = avcodec_open2(codec, encoder, nullptr);
    if (err < 0) Fail("", "cannot open the FFV1 encoder", err);
    err = avcodec_parameters_from_context(stream->codecpar, codec);
    if (err < 0) Fail("", "cannot set up the video stream", err);
    stream->time_base = codec->time_base;
    stream->avg_frame_rate = codec->framerate;
    file.emplace(path);
    err = avio_open(&format->pb, file->temp_path().c_str(), AVIO_FLAG_WRITE);
    if (err < 0) Fail("", "cannot create " + file->temp_path().string(), err);
    err = avformat_write_header(format, nullptr);
    if (err < 0) Fail("", "cannot write the container header", err);
    header = true;
    frame->format = codec->pix_fmt;
    frame->width = size.width;
    frame->height = size.height;
  }

  // Sends `f` (null: flush) and writes what the encoder gives back.
  void Encode(AVFrame* f) {
    const std::string place = fmt::format("frame {}", written);
    int err = avcodec_send_frame(codec, f);
    if (err < 0) Fail(place, "cannot encode this frame", err);
    for (;;) {
      err = avcodec_receive_packet(codec, packet);
      if (err == AVERROR(EAGAIN) || err == AVERROR_EOF) return;
      if (err < 0) Fail(place, "cannot encode this frame", err);
      av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      err = av_interleaved_write_frame(format, packet);
      if (err < 0) Fail(place, "cannot write this frame", err);
    }
  }
};

Ffv1Writer::Ffv1Writer(const std::filesystem::path& path, const Ffv1WriterOptions& options)
    : state_(std::make_unique<State>()) {
  if (!options.Check()) throw UsageError("invalid Ffv1WriterOptions");
  state_->path = path;
  state_->options = options;
  if (av_guess_format(nullptr, path.string().c_str(), nullptr) == nullptr) {
    throw DataError(path, "", "no video container known for this file name's extension");
  }
}

Ffv1Writer::~Ffv1Writer() = default;

std::int64_t Ffv1Writer::frames_written() const { return state_->written; }

void Ffv1Writer::Write(const cv::Mat& image) {
  State& s = *state_;
  const std::string place = fmt::format("frame {}", s.written);
  if (s.closed) throw DataError(s.path, place, "the video is already closed");
  if (image.empty() || (image.type() != CV_8UC1 && image.type() != CV_8UC3)) {
    throw DataError(s.path, place, "frames must be 8-bit grey or BGR images");
  }
  if (s.type < 0) s.Open(image);
  if (image.type() != s.type || image.size() != s.size) {
    throw DataError(s.path, place,
                    fmt::format("a {}x{} {} frame in a {}x{} {} video", image.cols, image.rows,
                                image.channels() == 1 ? "grey" : "colour", s.size.width,
                                s.size.height, s.type == CV_8UC1 ? "grey" : "colour"));
  }
  int err = av_frame_get_buffer(s.frame, 0);
  if (err < 0) s.Fail(place, "out of memory", err);
  if (s.codec->pix_fmt == AV_PIX_FMT_YUV420P) {
    // I420: the Y plane, then U and V at half size, one after the other.
    cv::Mat i420;
    cv::cvtColor(image, i420, cv::COLOR_BGR2YUV_I420);
    const int w = s.size.width, h = s.size.height;
    const std::uint8_t* src = i420.ptr<std::uint8_t>();
    const int widths[3] = {w, w / 2, w / 2}, heights[3] = {h, h / 2, h / 2};
    for (int p = 0; p < 3; ++p) {
      for (int y = 0; y < heights[p]; ++y, src += widths[p]) {
        std::copy(src, src + widths[p], s.frame->data[p] + y * s.frame->linesize[p]);
      }
    }
    s.frame->color_range = AVCOL_RANGE_MPEG;
  } else {
    cv::Mat target(s.size, s.type == CV_8UC1 ? CV_8UC1 : CV_8UC4, s.frame->data[0],
                   static_cast<std::size_t>(s.frame->linesize[0]));
    if (s.type == CV_8UC1) {
      image.copyTo(target);
    } else {
      cv::cvtColor(image, target, cv::COLOR_BGR2BGRA);
    }
  }
  s.frame->pts = s.written;
  s.Encode(s.frame);
  av_frame_unref(s.frame);
  s.frame->format = s.codec->pix_fmt;
  s.frame->width = s.size.width;
  s.frame->height = s.size.height;
  ++s.written;
}

void Ffv1Writer::Close() {
  State& s = *state_;
  if (s.closed) return;
  if (s.type < 0) throw DataError(s.path, "", "no frame was written");
  s.Encode(nullptr);
  const int err = av_write_trailer(s.format);
  if (err < 0) s.Fail("", "cannot finish the container", err);
  avio_closep(&s.format->pb);
  s.file->Commit();
  s.closed = true;
}

}  // namespace labial::capture
