#include "capture/recording.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <regex>
#include <thread>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "capture/calibration.h"
#include "capture/video.h"
#include "core/error.h"
#include "core/io/fingerprint.h"
#include "core/log.h"

namespace labial::capture {
namespace {

// "%05d" style conversion: prefix, width flag, suffix.
const std::regex kPrintf(R"(%(0?\d*)d)");

bool HasPrintf(const std::string& s) { return std::regex_search(s, kPrintf); }
bool HasGlob(const std::string& s) { return s.find_first_of("*?[") != std::string::npos; }

std::string RegexEscape(const std::string& s) {
  static const std::regex special(R"([.^$|()\[\]{}*+?\\])");
  return std::regex_replace(s, special, R"(\$&)");
}

std::string Summarise(const std::vector<std::int64_t>& frames) {
  std::string out;
  const std::size_t shown = std::min<std::size_t>(frames.size(), 10);
  for (std::size_t i = 0; i < shown; ++i) out += (i ? ", " : "") + std::to_string(frames[i]);
  if (frames.size() > shown) out += fmt::format(" and {} more", frames.size() - shown);
  return out;
}

}  // namespace

bool IsImageSequence(const std::string& source) { return HasPrintf(source) || HasGlob(source); }

bool RecordingOptions::Check() const {
  return rate_hz > 0 && std::isfinite(rate_hz) && max_first_index >= 0 &&
         max_frame_count_difference >= 0 && max_rate_difference >= 0 && decoder_threads >= 0 &&
         read_ahead >= 0;
}

std::map<std::string, std::string> RecordingOptions::ToMap() const {
  // Not the decoding threads nor the read-ahead: the frames are the same whatever they are. The
  // decoder is: libavcodec's luma and cv::VideoCapture's grey of YUV video differ.
  return {{"rate_hz", OptionValue(rate_hz)},
          {"max_first_index", OptionValue(max_first_index)},
          {"grayscale", OptionValue(grayscale)},
          {"max_frame_count_difference", OptionValue(max_frame_count_difference)},
          {"max_rate_difference", OptionValue(max_rate_difference)},
          {"video_backend", video_backend == VideoBackend::kFfmpeg ? "ffmpeg" : "opencv"}};
}

// One camera's frames: a list of files (with holes for dropped frames) or a video.
class StereoRecording::Source {
 public:
  Source(const std::string& source, const RecordingOptions& options) : options_(options) {
    info_.source = source;
    if (HasPrintf(source)) {
      OpenPattern(source);
    } else if (HasGlob(source)) {
      OpenGlob(source);
    } else {
      OpenVideo(source);
    }
  }

  const SourceInfo& info() const { return info_; }

  // Frame `index` (0-based from the first file). Empty Mat for a dropped frame.
  cv::Mat Read(std::int64_t index) {
    if (reader_) {
      if (index != reader_->next_index()) reader_->Seek(index);
      cv::Mat frame;
      // Read() throws the DataError naming the file and frame itself.
      if (!reader_->Read(&frame)) {
        throw DataError(info_.source, fmt::format("frame {}", index),
                        "cannot decode this video frame (truncated or damaged video)");
      }
      return frame;
    }
    if (info_.is_video) {
      if (index != video_next_) {
        video_.set(cv::CAP_PROP_POS_FRAMES, static_cast<double>(index));
        video_next_ = index;
      }
      cv::Mat frame;
      if (!video_.read(frame) || frame.empty()) {
        throw DataError(info_.source, fmt::format("frame {}", index),
                        "cannot decode this video frame (truncated or damaged video)");
      }
      ++video_next_;
      return Convert(frame);
    }
    const std::filesystem::path& file = files_.at(static_cast<std::size_t>(index));
    if (file.empty()) return cv::Mat();
    cv::Mat image =
        cv::imread(file.string(), options_.grayscale ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
    if (image.empty()) {
      std::error_code ec;
      const auto bytes = std::filesystem::file_size(file, ec);
      throw DataError(file, fmt::format("frame {}", index),
                      ec ? "cannot read this image: " + ec.message()
                         : fmt::format("cannot decode this image ({} bytes: damaged, truncated or "
                                       "not an image format OpenCV reads)",
                                       bytes));
    }
    return image;
  }

 private:
  cv::Mat Convert(const cv::Mat& frame) const {
    if (options_.grayscale && frame.channels() == 3) {
      cv::Mat grey;
      cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
      return grey;
    }
    if (!options_.grayscale && frame.channels() == 1) {
      cv::Mat colour;
      cv::cvtColor(frame, colour, cv::COLOR_GRAY2BGR);
      return colour;
    }
    return frame;
  }

  // Files by frame number -> a dense list from the first number, holes for missing numbers.
  void FromNumbered(const std::map<std::int64_t, std::filesystem::path>& numbered) {
    if (numbered.empty()) throw DataError(info_.source, "", "no image of this sequence exists");
    info_.first_index = numbered.begin()->first;
    const std::int64_t last = numbered.rbegin()->first;
    files_.assign(static_cast<std::size_t>(last - info_.first_index + 1), {});
    for (const auto& [n, path] : numbered) {
      files_[static_cast<std::size_t>(n - info_.first_index)] = path;
    }
    for (std::size_t i = 0; i < files_.size(); ++i) {
      if (files_[i].empty())
        info_.dropped_frames.push_back(info_.first_index + static_cast<std::int64_t>(i));
    }
    info_.num_frames = static_cast<std::int64_t>(files_.size());
    info_.rate_hz = options_.rate_hz;
    const cv::Mat first = cv::imread(numbered.begin()->second.string(), cv::IMREAD_UNCHANGED);
    if (first.empty())
      throw DataError(numbered.begin()->second, "frame 0", "cannot decode this image");
    info_.width = first.cols;
    info_.height = first.rows;
  }

  void OpenPattern(const std::string& pattern) {
    const std::filesystem::path p(pattern);
    const std::string name = p.filename().string();
    std::smatch m;
    if (!std::regex_search(name, m, kPrintf) || HasPrintf(p.parent_path().string())) {
      throw DataError(pattern, "", "the frame number pattern (%d, %05d) must be in the file name");
    }
    const std::string prefix = m.prefix().str(), suffix = m.suffix().str();
    if (HasPrintf(suffix)) throw DataError(pattern, "", "more than one %d in the file name");
    const std::regex file_re(RegexEscape(prefix) + "(\\d+)" + RegexEscape(suffix));
    const std::filesystem::path dir = p.parent_path().empty() ? "." : p.parent_path();
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) throw DataError(dir, "", "no such folder");
    std::map<std::int64_t, std::filesystem::path> numbered;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
      const std::string file = entry.path().filename().string();
      std::smatch fm;
      if (!std::regex_match(file, fm, file_re)) continue;
      const std::int64_t n = std::stoll(fm[1].str());
      // The file must be the pattern's own spelling of n (%05d: 00012, not 012).
      char expected[512];
      std::snprintf(expected, sizeof(expected), ("%" + m[1].str() + "lld").c_str(),
                    static_cast<long long>(n));
      if (fm[1].str() != expected) continue;
      numbered[n] = entry.path();
    }
    // The sequence starts at its first number found in [0, max_first_index].
    while (!numbered.empty() && numbered.begin()->first < 0) numbered.erase(numbered.begin());
    if (!numbered.empty() && numbered.begin()->first > options_.max_first_index) {
      throw DataError(pattern, "",
                      fmt::format("the first image is number {}, beyond {} (max_first_index)",
                                  numbered.begin()->first, options_.max_first_index));
    }
    FromNumbered(numbered);
  }

  void OpenGlob(const std::string& pattern) {
    const std::vector<std::filesystem::path> files = ExpandGlob(pattern);
    static const std::regex digits(R"((\d+))");
    std::map<std::int64_t, std::filesystem::path> numbered;
    bool all_numbered = true;
    for (const auto& f : files) {
      const std::string stem = f.stem().string();
      std::sregex_iterator it(stem.begin(), stem.end(), digits), end;
      std::string last;
      for (; it != end; ++it) last = (*it)[1].str();
      if (last.empty() || last.size() > 15) {
        all_numbered = false;
        break;
      }
      const std::int64_t n = std::stoll(last);
      if (!numbered.emplace(n, f).second) {
        throw DataError(f, "",
                        fmt::format("frame number {} also belongs to {}", n, numbered[n].string()));
      }
    }
    if (!all_numbered) {
      // No frame numbers in the names: frames in sorted order, none can be seen as dropped.
      numbered.clear();
      for (std::size_t i = 0; i < files.size(); ++i)
        numbered[static_cast<std::int64_t>(i)] = files[i];
    }
    FromNumbered(numbered);
  }

  void OpenVideo(const std::string& path) {
    info_.is_video = true;
    if (!std::filesystem::exists(path)) throw DataError(path, "", "no such video file");
    std::optional<DataError> ffmpeg_error;
    if (options_.video_backend == VideoBackend::kFfmpeg) {
      try {
        VideoReaderOptions reader;
        reader.grayscale = options_.grayscale;
        reader.threads = options_.decoder_threads;
        if (reader.threads == 0) {
          // Both cameras decode at once with read-ahead: half the cores each.
          const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
          reader.threads = options_.read_ahead > 0 ? std::max(1, cores / 2) : cores;
        }
        reader_ = std::make_unique<VideoReader>(path, reader);
        info_.width = reader_->width();
        info_.height = reader_->height();
        info_.rate_hz = reader_->rate_hz();
        if (!(info_.rate_hz > 0) || !std::isfinite(info_.rate_hz)) info_.rate_hz = options_.rate_hz;
        info_.num_frames = reader_->num_frames();
        if (info_.num_frames == 0) throw DataError(path, "", "the video has no frames");
        info_.decoder =
            fmt::format("ffmpeg {} {}, {} {} threads", reader_->codec_name(),
                        reader_->pixel_format(), reader_->threads(), reader_->thread_kind());
        return;
      } catch (const DataError& e) {
        // cv::VideoCapture may still read it (another backend); else this error is the clearer.
        reader_.reset();
        ffmpeg_error = e;
      }
    }
    if (!video_.open(path)) {
      if (ffmpeg_error) throw *ffmpeg_error;
      throw DataError(path, "", "cannot open this video (unknown format?)");
    }
    if (ffmpeg_error) {
      Log().info("{}: decoded with cv::VideoCapture ({})", path, ffmpeg_error->message());
    }
    info_.decoder = "opencv";
    info_.width = static_cast<int>(video_.get(cv::CAP_PROP_FRAME_WIDTH));
    info_.height = static_cast<int>(video_.get(cv::CAP_PROP_FRAME_HEIGHT));
    info_.rate_hz = video_.get(cv::CAP_PROP_FPS);
    if (!(info_.rate_hz > 0) || !std::isfinite(info_.rate_hz)) info_.rate_hz = options_.rate_hz;
    const double count = video_.get(cv::CAP_PROP_FRAME_COUNT);
    info_.num_frames = count > 0 && std::isfinite(count) ? static_cast<std::int64_t>(count) : 0;
    if (info_.num_frames == 0) throw DataError(path, "", "the video has no frames");
  }

  RecordingOptions options_;
  SourceInfo info_;
  std::vector<std::filesystem::path> files_;  // image sequences; empty path = dropped frame
  std::unique_ptr<VideoReader> reader_;       // videos FFmpeg reads
  cv::VideoCapture video_;                    // the others
  std::int64_t video_next_ = 0;

 public:
  int decoder_threads() const { return reader_ ? reader_->threads() : 1; }
};

// Reads one camera's frames [from, to) in a background thread, up to `capacity` ahead of Pop().
// An error ends the thread and is rethrown by Pop() at the frame that failed.
class StereoRecording::ReadAhead {
 public:
  struct Item {
    cv::Mat image;
    std::any result;
    std::exception_ptr error;
  };

  ReadAhead(Source* source, int camera, const FrameWork& work, std::int64_t from, std::int64_t to,
            int capacity)
      : source_(source),
        camera_(camera),
        work_(work),
        next_pop_(from),
        capacity_(static_cast<std::size_t>(capacity)) {
    thread_ = std::thread([this, from, to] { Run(from, to); });
  }
  ~ReadAhead() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    thread_.join();
  }
  ReadAhead(const ReadAhead&) = delete;
  ReadAhead& operator=(const ReadAhead&) = delete;

  std::int64_t next_pop() const { return next_pop_; }

  Item Pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return !queue_.empty(); });
    Item item = std::move(queue_.front());
    queue_.pop_front();
    lock.unlock();
    changed_.notify_all();
    ++next_pop_;
    if (item.error) std::rethrow_exception(item.error);
    return item;
  }

 private:
  void Run(std::int64_t from, std::int64_t to) {
    for (std::int64_t i = from; i < to; ++i) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        changed_.wait(lock, [this] { return stop_ || queue_.size() < capacity_; });
        if (stop_) return;
      }
      Item item;
      try {
        item.image = source_->Read(i);
        if (work_ && !item.image.empty()) item.result = work_(camera_, i, item.image);
      } catch (...) {
        item.error = std::current_exception();
      }
      const bool failed = static_cast<bool>(item.error);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        queue_.push_back(std::move(item));
      }
      changed_.notify_all();
      if (failed) return;
    }
  }

  Source* source_;
  int camera_;
  FrameWork work_;
  std::int64_t next_pop_;
  std::size_t capacity_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Item> queue_;
  bool stop_ = false;
  std::thread thread_;  // last: started once the rest is set up
};

StereoRecording::StereoRecording(const std::string& left_source, const std::string& right_source,
                                 const RecordingOptions& options)
    : options_(options) {
  if (!options.Check()) throw UsageError("invalid RecordingOptions");
  left_ = std::make_unique<Source>(left_source, options);
  right_ = std::make_unique<Source>(right_source, options);
  check_.left = left_->info();
  check_.right = right_->info();
  const SourceInfo& l = check_.left;
  const SourceInfo& r = check_.right;
  check_.num_frames = std::min(l.num_frames, r.num_frames);
  const std::int64_t difference = std::abs(l.num_frames - r.num_frames);
  if (difference > 0) {
    const std::string message =
        fmt::format("left has {} frames, right has {}", l.num_frames, r.num_frames);
    if (difference > options.max_frame_count_difference) {
      throw DataError(left_source, "",
                      message + fmt::format(" (more than the {} tolerated); right: {}",
                                            options.max_frame_count_difference, right_source));
    }
    check_.in_sync = false;
    check_.problems.push_back(message + fmt::format("; cut to {}", check_.num_frames));
  }
  if (std::abs(l.rate_hz - r.rate_hz) >
      options.max_rate_difference * std::max(l.rate_hz, r.rate_hz)) {
    throw DataError(
        left_source, "",
        fmt::format("left runs at {} Hz, right ({}) at {} Hz", l.rate_hz, right_source, r.rate_hz));
  }
  if (l.width != r.width || l.height != r.height) {
    check_.problems.push_back(fmt::format("left images are {}x{}, right images {}x{}", l.width,
                                          l.height, r.width, r.height));
  }
  // Dropped frames, as 0-based stereo frame indices.
  const auto relative = [](const SourceInfo& s) {
    std::vector<std::int64_t> out;
    for (std::int64_t n : s.dropped_frames) out.push_back(n - s.first_index);
    return out;
  };
  const std::vector<std::int64_t> ld = relative(l), rd = relative(r);
  if (!ld.empty() || !rd.empty()) {
    if (ld != rd) check_.in_sync = false;
    if (!ld.empty()) {
      check_.problems.push_back(fmt::format("left camera dropped {} frames, at stereo frames {}",
                                            ld.size(), Summarise(ld)));
    }
    if (!rd.empty()) {
      check_.problems.push_back(fmt::format("right camera dropped {} frames, at stereo frames {}",
                                            rd.size(), Summarise(rd)));
    }
  }
  for (const std::string& p : check_.problems)
    Log().warn("{} / {}: {}", left_source, right_source, p);
}

StereoRecording::~StereoRecording() {
  left_ahead_.reset();
  right_ahead_.reset();
}

int StereoRecording::reader_threads() const { return options_.read_ahead > 0 ? 2 : 0; }

int StereoRecording::decoder_threads_per_camera() const {
  return std::max(left_->decoder_threads(), right_->decoder_threads());
}

bool StereoRecording::Next(StereoFrame* frame) {
  if (next_ >= check_.num_frames) return false;
  frame->index = next_;
  frame->time_s = static_cast<double>(next_) / rate_hz();
  if (options_.read_ahead > 0) {
    if (!left_ahead_ || left_ahead_->next_pop() != next_) {
      left_ahead_.reset();
      right_ahead_.reset();
      left_ahead_ = std::make_unique<ReadAhead>(left_.get(), 0, work_, next_, check_.num_frames,
                                                options_.read_ahead);
      right_ahead_ = std::make_unique<ReadAhead>(right_.get(), 1, work_, next_, check_.num_frames,
                                                 options_.read_ahead);
    }
    // Left first, as without read-ahead: the left camera's error is the one reported.
    ReadAhead::Item left = left_ahead_->Pop();
    ReadAhead::Item right = right_ahead_->Pop();
    frame->left = std::move(left.image);
    frame->right = std::move(right.image);
    frame->left_result = std::move(left.result);
    frame->right_result = std::move(right.result);
  } else {
    frame->left = left_->Read(next_);
    frame->left_result.reset();
    if (work_ && !frame->left.empty()) frame->left_result = work_(0, next_, frame->left);
    frame->right = right_->Read(next_);
    frame->right_result.reset();
    if (work_ && !frame->right.empty()) frame->right_result = work_(1, next_, frame->right);
  }
  frame->left_dropped = frame->left.empty();
  frame->right_dropped = frame->right.empty();
  ++next_;
  return true;
}

void StereoRecording::SetFrameWork(FrameWork work) {
  left_ahead_.reset();  // restarted with the work by Next()
  right_ahead_.reset();
  work_ = std::move(work);
}

void StereoRecording::Seek(std::int64_t index) {
  next_ = std::clamp<std::int64_t>(index, 0, check_.num_frames);
  if (left_ahead_ && left_ahead_->next_pop() != next_) {
    left_ahead_.reset();  // restarted from next_ by Next()
    right_ahead_.reset();
  }
}

std::string RecordingCheck::Report() const {
  std::string out = fmt::format("{} stereo frames at {} Hz ({}x{}); {}\n", num_frames, left.rate_hz,
                                left.width, left.height, in_sync ? "in sync" : "NOT in sync");
  for (const std::string& p : problems) out += "  " + p + "\n";
  return out;
}

}  // namespace labial::capture
