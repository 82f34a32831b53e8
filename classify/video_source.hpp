#pragma once
// Frame sources for the stream classifiers: a video file that OpenCV's
// VideoCapture reads (FFmpeg backend: AVI, MP4, MKV, ...), a folder of
// images (an image sequence, in name order), or frames pushed through the
// API by a control system.
//
// A stream never blocks its caller for long:
//  - files and folders are read by a reader thread into a small queue;
//    next() waits at most stall_timeout_s for a frame and then throws
//    kUnavailable ("stalled"), so a video that stops delivering (a pipe, a
//    camera) is an error, not a hang;
//  - push() into a PushedFrameSource never waits: a full queue drops the
//    oldest frame (or refuses the new one) and counts it.
// The end of a video is next() returning nullopt; a video that ends before
// the frame count its container declares is kDataLoss. A frame of another
// size than the stream's first is kInvalidInput naming both sizes.
//
// Frames are grey Volume<float> in [0, 1] (8-bit / 255, 16-bit / 65535;
// colour converted to grey), one slice, spacing = pixel_size_m (1 mm when
// unknown). OpenCV types stay in the .cpp (STYLE.md).

#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/volume.hpp"

namespace mrnav::classify {

struct VideoFrame {
  std::size_t index = 0;  // 0, 1, ... in stream order (counting dropped frames)
  double time_s = 0.0;    // index / fps
  Volume<float> grey;
};

struct VideoSourceOptions {
  double pixel_size_m = 0.0;     // 0: unknown (spacing 1 mm)
  double fps = 0.0;              // 0: the file's rate, else 60 (image sequences and pushed frames)
  double stall_timeout_s = 2.0;  // next() waits at most this long for a frame
  std::size_t queue_frames = 8;  // read-ahead of the reader thread
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The next frame; nullopt at the end of the stream. Throws mrnav::Error:
  // kUnavailable when no frame came within stall_timeout_s, kInvalidInput for
  // an unreadable frame or one of another size, kDataLoss for a video that
  // ended early.
  virtual std::optional<VideoFrame> next() = 0;
  virtual std::string describe() const = 0;  // for messages: the path, or "pushed frames"
  virtual double fps() const = 0;
};

// Throws kNotFound for a missing path, kInvalidInput when OpenCV cannot open it. Decoding problems come from next().
std::unique_ptr<FrameSource> open_video_file(const std::filesystem::path& path, const VideoSourceOptions& options = {});
// The folder's .png/.tif/.tiff/.jpg/.jpeg/.bmp files by name. Throws kNotFound
// for a missing folder, kInvalidInput for a folder without images.
// `skip` names files to leave out (e.g. the calibration image).
std::unique_ptr<FrameSource> open_image_sequence(const std::filesystem::path& folder, const VideoSourceOptions& options = {},
                                                 const std::vector<std::string>& skip = {});
// A folder: an image sequence; a file: a video.
std::unique_ptr<FrameSource> open_frame_source(const std::filesystem::path& path, const VideoSourceOptions& options = {},
                                               const std::vector<std::string>& skip = {});
// Frames from `read` on a reader thread (nullopt: the end). `read` should
// return now and then (it is not interrupted): a stuck read makes next()
// report the stall, and the thread is left behind at destruction.
std::unique_ptr<FrameSource> open_reader_source(std::function<std::optional<Volume<float>>()> read, std::string description,
                                                const VideoSourceOptions& options = {});

// One grey image file as a frame in [0, 1]. Throws kNotFound / kInvalidInput.
Volume<float> read_grey_image(const std::filesystem::path& path, double pixel_size_m = 0.0);

enum class QueueOverflow { kDropOldest, kRejectNewest };

struct PushResult {
  bool accepted = false;      // the frame is queued
  bool dropped_oldest = false;  // an older frame made room for it
};

// Frames pushed by a producer (a camera callback, a control system).
class PushedFrameSource : public FrameSource {
 public:
  // Throws kInvalidInput for capacity 0.
  explicit PushedFrameSource(std::size_t capacity = 8, QueueOverflow overflow = QueueOverflow::kDropOldest,
                             const VideoSourceOptions& options = {});
  ~PushedFrameSource() override;
  // Never waits for the consumer. Throws kInvalidInput for an empty frame, a
  // 3D one, one of another size than the first, or a push after close().
  PushResult push(Volume<float> frame);
  void close();  // the end of the stream: next() drains the queue, then returns nullopt
  std::optional<VideoFrame> next() override;
  std::string describe() const override { return "pushed frames"; }
  double fps() const override;
  std::size_t dropped() const;  // frames dropped or refused so far

 private:
  struct Queue;
  std::unique_ptr<Queue> queue_;
};

}  // namespace mrnav::classify
