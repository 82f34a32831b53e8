#include "classify/video_source.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "classify/labelled_image.hpp"
#include "core/error.hpp"
#include "core/opencv_adapt.hpp"

namespace mrnav::classify {
namespace fs = std::filesystem;
namespace {

constexpr double kDefaultFps = 60.0;  // thesis 6.2.2


Volume<float> to_grey(const cv::Mat& image, double pixel_size_m, const std::string& where) {
  if (image.empty()) throw Error(ErrorCode::kInvalidInput, where + ": not a readable image");
  cv::Mat grey = image;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4) cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  else if (image.channels() != 1) throw Error(ErrorCode::kInvalidInput, where + ": " + std::to_string(image.channels()) + " channels");
  double scale = 1.0;
  switch (grey.depth()) {
    case CV_8U: scale = 1.0 / 255.0; break;
    case CV_16U: scale = 1.0 / 65535.0; break;
    case CV_32F: scale = 1.0; break;
    default: throw Error(ErrorCode::kInvalidInput, where + ": pixel type other than 8/16-bit or float");
  }
  cv::Mat f;
  grey.convertTo(f, CV_32F, scale);
  Volume<float> v(image_plane_geometry(f.cols, f.rows, pixel_size_m));
  for (int y = 0; y < f.rows; ++y) std::copy_n(f.ptr<float>(y), f.cols, v.slice_data(0) + static_cast<std::size_t>(y) * static_cast<std::size_t>(f.cols));
  return v;
}

std::string size_text(const std::array<std::size_t, 3>& d) { return std::to_string(d[0]) + " x " + std::to_string(d[1]); }

// The queue between a producer (reader thread or push()) and next().
struct FrameQueue {
  std::mutex mutex;
  std::condition_variable has_frame, has_room;
  std::deque<VideoFrame> frames;
  std::size_t capacity = 8;
  bool ended = false;   // no more frames will come
  bool stop = false;    // the consumer is gone (reader thread: stop reading)
  std::exception_ptr error;
  std::optional<std::array<std::size_t, 3>> dims;
  std::size_t next_index = 0;
  std::size_t delivered = 0;
  std::size_t dropped = 0;
  double fps = kDefaultFps;

  // With the lock held: the frame's checks; throws for a bad frame.
  VideoFrame stamp(Volume<float> grey, const std::string& where) {
    if (grey.dims()[2] != 1 || grey.voxels().empty()) throw Error(ErrorCode::kInvalidInput, where + ": frame " + std::to_string(next_index) + " is empty or not 2D");
    if (!dims) dims = grey.dims();
    if (grey.dims() != *dims) {
      throw Error(ErrorCode::kInvalidInput, where + ": frame " + std::to_string(next_index) + " is " + size_text(grey.dims()) +
                                                " pixels, the stream's frames are " + size_text(*dims) + " (frames of changing size)");
    }
    VideoFrame f;
    f.index = next_index++;
    f.time_s = static_cast<double>(f.index) / fps;
    f.grey = std::move(grey);
    return f;
  }

  std::optional<VideoFrame> pop(double stall_timeout_s, const std::string& where) {
    std::unique_lock lock(mutex);
    const auto ready = [&] { return !frames.empty() || ended || error; };
    if (!has_frame.wait_for(lock, std::chrono::duration<double>(stall_timeout_s), ready)) {
      throw Error(ErrorCode::kUnavailable, where + ": the stream stalled: no frame for " + std::to_string(stall_timeout_s) + " s after " +
                                               std::to_string(delivered) + " frames");
    }
    if (!frames.empty()) {
      VideoFrame f = std::move(frames.front());
      frames.pop_front();
      ++delivered;
      has_room.notify_one();
      return f;
    }
    if (error) std::rethrow_exception(error);
    return std::nullopt;
  }
};

// A FrameSource fed by a reader thread.
class ReaderSource : public FrameSource {
 public:
  using Read = std::function<std::optional<Volume<float>>()>;
  ReaderSource(Read read, std::string description, const VideoSourceOptions& options, double fps)
      : state_(std::make_shared<State>()), description_(std::move(description)), options_(options) {
    state_->queue.capacity = std::max<std::size_t>(1, options.queue_frames);
    state_->queue.fps = fps > 0.0 ? fps : kDefaultFps;
    thread_ = std::thread([state = state_, read = std::move(read), where = description_] {
      for (;;) {
        std::optional<Volume<float>> grey;
        try {
          grey = read();
        } catch (...) {
          std::lock_guard lock(state->queue.mutex);
          state->queue.error = std::current_exception();
          break;
        }
        std::unique_lock lock(state->queue.mutex);
        if (!grey) {
          state->queue.ended = true;
          break;
        }
        try {
          VideoFrame f = state->queue.stamp(std::move(*grey), where);
          state->queue.has_room.wait(lock, [&] { return state->queue.stop || state->queue.frames.size() < state->queue.capacity; });
          if (state->queue.stop) break;
          state->queue.frames.push_back(std::move(f));
          state->queue.has_frame.notify_one();
        } catch (...) {
          state->queue.error = std::current_exception();
          break;
        }
      }
      std::lock_guard lock(state->queue.mutex);
      state->finished = true;
      state->queue.has_frame.notify_all();
      state->done.notify_all();
    });
  }
  ~ReaderSource() override {
    std::unique_lock lock(state_->queue.mutex);
    state_->queue.stop = true;
    state_->queue.has_room.notify_all();
    // A read stuck in the decoder cannot be interrupted: leave the thread
    // behind (it owns its state) rather than hang the caller.
    const bool finished = state_->done.wait_for(lock, std::chrono::seconds(1), [&] { return state_->finished; });
    lock.unlock();
    if (finished) thread_.join();
    else thread_.detach();
  }
  std::optional<VideoFrame> next() override { return state_->queue.pop(options_.stall_timeout_s, description_); }
  std::string describe() const override { return description_; }
  double fps() const override { return state_->queue.fps; }

 private:
  struct State {
    FrameQueue queue;
    bool finished = false;
    std::condition_variable done;
  };
  std::shared_ptr<State> state_;
  std::string description_;
  VideoSourceOptions options_;
  std::thread thread_;
};

bool is_image_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp";
}

}  // namespace

Volume<float> read_grey_image(const fs::path& path, double pixel_size_m) {
  if (!fs::exists(path)) throw Error(ErrorCode::kNotFound, path.string() + ": no such image");
  return to_grey(read_image_file(path, cv::IMREAD_UNCHANGED), pixel_size_m, path.string());
}

std::unique_ptr<FrameSource> open_reader_source(std::function<std::optional<Volume<float>>()> read, std::string description,
                                                const VideoSourceOptions& options) {
  return std::make_unique<ReaderSource>(std::move(read), std::move(description), options, options.fps);
}

std::unique_ptr<FrameSource> open_video_file(const fs::path& path, const VideoSourceOptions& options) {
  if (!fs::exists(path)) throw Error(ErrorCode::kNotFound, path.string() + ": no such video file");
  if (fs::is_directory(path)) throw Error(ErrorCode::kInvalidInput, path.string() + ": a folder, not a video file");
  // Opened here for the frame rate and a clear error; read on the reader thread.
  auto capture = std::make_shared<cv::VideoCapture>(path.string(), cv::CAP_FFMPEG);
  if (!capture->isOpened()) {
    throw Error(ErrorCode::kInvalidInput, path.string() + ": not a video OpenCV can read (FFmpeg backend)");
  }
  const double file_fps = capture->get(cv::CAP_PROP_FPS);
  const double fps = options.fps > 0.0 ? options.fps : (file_fps > 0.0 && file_fps < 1e4 ? file_fps : kDefaultFps);
  const auto declared = static_cast<long long>(capture->get(cv::CAP_PROP_FRAME_COUNT));
  auto read_count = std::make_shared<long long>(0);
  const std::string where = path.string();
  const double pixel = options.pixel_size_m;
  auto read = [capture, declared, read_count, where, pixel]() -> std::optional<Volume<float>> {
    cv::Mat m;
    if (!capture->read(m) || m.empty()) {
      // Containers estimate their frame count from the duration at times: one frame of slack.
      if (declared > 0 && *read_count + 1 < declared) {
        throw Error(ErrorCode::kDataLoss, where + ": the video ended after " + std::to_string(*read_count) + " of the " +
                                              std::to_string(declared) + " frames its container declares (truncated or corrupt)");
      }
      return std::nullopt;
    }
    ++*read_count;
    return to_grey(m, pixel, where + ": frame " + std::to_string(*read_count - 1));
  };
  return std::make_unique<ReaderSource>(std::move(read), where, options, fps);
}

std::unique_ptr<FrameSource> open_image_sequence(const fs::path& folder, const VideoSourceOptions& options, const std::vector<std::string>& skip) {
  if (!fs::exists(folder)) throw Error(ErrorCode::kNotFound, folder.string() + ": no such folder");
  if (!fs::is_directory(folder)) throw Error(ErrorCode::kInvalidInput, folder.string() + ": not a folder");
  auto files = std::make_shared<std::vector<fs::path>>();
  for (const auto& e : fs::directory_iterator(folder)) {
    if (!e.is_regular_file() || !is_image_file(e.path())) continue;
    if (std::find(skip.begin(), skip.end(), e.path().filename().string()) != skip.end()) continue;
    files->push_back(e.path());
  }
  std::sort(files->begin(), files->end());
  if (files->empty()) throw Error(ErrorCode::kInvalidInput, folder.string() + ": no image files (.png, .tif, .jpg, .bmp)");
  auto at = std::make_shared<std::size_t>(0);
  const double pixel = options.pixel_size_m;
  auto read = [files, at, pixel]() -> std::optional<Volume<float>> {
    if (*at >= files->size()) return std::nullopt;
    const fs::path& p = (*files)[(*at)++];
    return to_grey(read_image_file(p, cv::IMREAD_UNCHANGED), pixel, p.string());
  };
  return std::make_unique<ReaderSource>(std::move(read), folder.string(), options, options.fps);
}

std::unique_ptr<FrameSource> open_frame_source(const fs::path& path, const VideoSourceOptions& options, const std::vector<std::string>& skip) {
  if (fs::is_directory(path)) return open_image_sequence(path, options, skip);
  return open_video_file(path, options);
}

struct PushedFrameSource::Queue {
  FrameQueue queue;
  QueueOverflow overflow = QueueOverflow::kDropOldest;
  bool closed = false;
  VideoSourceOptions options;
};

PushedFrameSource::PushedFrameSource(std::size_t capacity, QueueOverflow overflow, const VideoSourceOptions& options)
    : queue_(std::make_unique<Queue>()) {
  if (capacity == 0) throw Error(ErrorCode::kInvalidInput, "pushed frames: the queue needs a capacity of at least 1");
  queue_->queue.capacity = capacity;
  queue_->queue.fps = options.fps > 0.0 ? options.fps : kDefaultFps;
  queue_->overflow = overflow;
  queue_->options = options;
}

PushedFrameSource::~PushedFrameSource() = default;

PushResult PushedFrameSource::push(Volume<float> frame) {
  FrameQueue& q = queue_->queue;
  std::lock_guard lock(q.mutex);
  if (queue_->closed) throw Error(ErrorCode::kInvalidInput, "pushed frames: push after close()");
  PushResult r;
  VideoFrame f = q.stamp(std::move(frame), "pushed frames");
  if (q.frames.size() >= q.capacity) {
    ++q.dropped;
    if (queue_->overflow == QueueOverflow::kRejectNewest) return r;
    q.frames.pop_front();
    r.dropped_oldest = true;
  }
  q.frames.push_back(std::move(f));
  r.accepted = true;
  q.has_frame.notify_one();
  return r;
}

void PushedFrameSource::close() {
  std::lock_guard lock(queue_->queue.mutex);
  queue_->closed = true;
  queue_->queue.ended = true;
  queue_->queue.has_frame.notify_all();
}

std::optional<VideoFrame> PushedFrameSource::next() { return queue_->queue.pop(queue_->options.stall_timeout_s, "pushed frames"); }

double PushedFrameSource::fps() const { return queue_->queue.fps; }

std::size_t PushedFrameSource::dropped() const {
  std::lock_guard lock(queue_->queue.mutex);
  return queue_->queue.dropped;
}

}  // namespace mrnav::classify
