// Frame sources: a video file, an image sequence, pushed frames, and their
// bad inputs (missing, unreadable, truncated, stalled, changing size, full queue).

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "classify/synthetic_oocyte_stream.hpp"
#include "classify/video_source.hpp"
#include "core/error.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::classify {
namespace {
namespace fs = std::filesystem;

cv::Mat to_u8(const Volume<float>& v) {
  cv::Mat m(static_cast<int>(v.dims()[1]), static_cast<int>(v.dims()[0]), CV_8U);
  for (std::size_t i = 0; i < v.voxels().size(); ++i) m.data[i] = static_cast<std::uint8_t>(std::lround(v.voxels()[i] * 255.0f));
  return m;
}

Volume<float> frame_of(std::size_t w, std::size_t h, float value) {
  VolumeGeometry g;
  g.dims = {w, h, 1};
  return Volume<float>(g, value);
}

ErrorCode code_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.code();
  }
  ADD_FAILURE() << "no mrnav::Error";
  return ErrorCode::kInternal;
}

// A lossless FFV1 video of the first frames of a synthetic stream (FFmpeg backend).
fs::path write_video(const fs::path& dir, std::size_t frames) {
  OocyteStreamOptions o;
  o.frames = frames;
  const SyntheticOocyteStream s(o);
  const fs::path p = dir / "stream.avi";
  cv::VideoWriter w(p.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 60.0, cv::Size(640, 480), false);
  if (!w.isOpened()) return {};
  for (std::size_t k = 0; k < frames; ++k) w.write(to_u8(s.frame(k).grey));
  w.release();
  return p;
}

TEST(VideoSource, ReadsAVideoFileToItsEnd) {
  const fs::path dir = testing::scratch_dir();
  const fs::path video = write_video(dir, 12);
  if (video.empty()) GTEST_SKIP() << "OpenCV's FFmpeg backend cannot write FFV1 here";
  OocyteStreamOptions o;
  o.frames = 12;
  const SyntheticOocyteStream s(o);
  auto src = open_video_file(video);
  EXPECT_NEAR(src->fps(), 60.0, 1e-6);
  std::size_t n = 0;
  while (auto f = src->next()) {
    EXPECT_EQ(f->index, n);
    EXPECT_NEAR(f->time_s, static_cast<double>(n) / 60.0, 1e-12);
    ASSERT_EQ(f->grey.dims(), (std::array<std::size_t, 3>{640, 480, 1}));
    // FFV1 is lossless: the 8-bit frame comes back exactly.
    const Volume<float> truth = s.frame(n).grey;
    double worst = 0.0;
    for (std::size_t i = 0; i < truth.voxels().size(); ++i) worst = std::max(worst, double(std::abs(truth.voxels()[i] - f->grey.voxels()[i])));
    EXPECT_LT(worst, 0.5 / 255.0) << "frame " << n;
    ++n;
  }
  EXPECT_EQ(n, 12u);
  EXPECT_FALSE(src->next().has_value());  // stays at the end
}

TEST(VideoSource, MissingOrUnreadableVideoIsAClearError) {
  const fs::path dir = testing::scratch_dir();
  EXPECT_EQ(code_of([&] { open_video_file(dir / "none.avi"); }), ErrorCode::kNotFound);
  std::ofstream(dir / "text.avi") << "not a video at all\n";
  try {
    open_video_file(dir / "text.avi");
    FAIL() << "a text file opened as a video";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("text.avi"), std::string::npos) << e.what();
  }
  EXPECT_EQ(code_of([&] { open_video_file(dir); }), ErrorCode::kInvalidInput);  // a folder
}

TEST(VideoSource, TruncatedVideoEndsWithDataLossOrFewerFrames) {
  const fs::path dir = testing::scratch_dir();
  const fs::path video = write_video(dir, 20);
  if (video.empty()) GTEST_SKIP() << "OpenCV's FFmpeg backend cannot write FFV1 here";
  // Cut the file in the middle: the AVI header still declares 20 frames.
  const auto size = fs::file_size(video);
  fs::resize_file(video, size / 2);
  std::size_t n = 0;
  bool data_loss = false;
  try {
    auto src = open_video_file(video);
    while (src->next()) ++n;
  } catch (const Error& e) {
    data_loss = e.code() == ErrorCode::kDataLoss || e.code() == ErrorCode::kInvalidInput;
  }
  // Either reported, or (if the demuxer no longer trusts the header) fewer frames: never 20, never a hang.
  EXPECT_TRUE(data_loss || n < 20) << n << " frames";
  EXPECT_LT(n, 20u);
}

TEST(VideoSource, StalledReaderIsReportedNotWaitedFor) {
  std::atomic<bool> release{false};
  VideoSourceOptions o;
  o.stall_timeout_s = 0.2;
  int calls = 0;
  auto src = open_reader_source(
      [&]() -> std::optional<Volume<float>> {
        if (calls++ == 0) return frame_of(8, 8, 0.5f);
        while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(5));  // a camera that stopped
        return std::nullopt;
      },
      "stalling camera", o);
  ASSERT_TRUE(src->next().has_value());
  try {
    src->next();
    FAIL() << "a stalled stream returned";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kUnavailable);
    EXPECT_NE(std::string(e.what()).find("stalled"), std::string::npos) << e.what();
  }
  release = true;
  EXPECT_FALSE(src->next().has_value());
}

TEST(VideoSource, ImageSequenceInNameOrderAndChangingSizeIsAnError) {
  const fs::path dir = testing::scratch_dir();
  for (int k = 0; k < 3; ++k) cv::imwrite((dir / ("f" + std::to_string(k) + ".png")).string(), cv::Mat(480, 640, CV_8U, cv::Scalar(10 * k)));
  cv::imwrite((dir / "calibration.png").string(), cv::Mat(480, 640, CV_8U, cv::Scalar(255)));
  {
    auto src = open_image_sequence(dir, {}, {"calibration.png"});
    for (int k = 0; k < 3; ++k) {
      auto f = src->next();
      ASSERT_TRUE(f.has_value());
      EXPECT_NEAR(f->grey.voxels()[0], 10.0 * k / 255.0, 1e-6);
    }
    EXPECT_FALSE(src->next().has_value());
  }
  cv::imwrite((dir / "f3.png").string(), cv::Mat(240, 320, CV_8U, cv::Scalar(0)));
  auto src = open_image_sequence(dir, {}, {"calibration.png"});
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(src->next().has_value());
  try {
    src->next();
    FAIL() << "a frame of another size was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("changing size"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "g.png") << "broken";
  EXPECT_EQ(code_of([&] { auto s = open_image_sequence(dir / "none"); }), ErrorCode::kNotFound);
  const fs::path empty = dir / "empty";
  fs::create_directories(empty);
  EXPECT_EQ(code_of([&] { auto s = open_image_sequence(empty); }), ErrorCode::kInvalidInput);
  const fs::path broken = dir / "broken";
  fs::create_directories(broken);
  std::ofstream(broken / "a.png") << "broken";
  auto b = open_image_sequence(broken);
  EXPECT_EQ(code_of([&] { b->next(); }), ErrorCode::kInvalidInput);
}

TEST(PushedFrames, AFullQueueDropsTheOldestAndNeverBlocks) {
  PushedFrameSource src(3, QueueOverflow::kDropOldest);
  for (int k = 0; k < 5; ++k) {
    const PushResult r = src.push(frame_of(4, 4, static_cast<float>(k) / 10.0f));
    EXPECT_TRUE(r.accepted);
    EXPECT_EQ(r.dropped_oldest, k >= 3);
  }
  EXPECT_EQ(src.dropped(), 2u);
  src.close();
  std::vector<std::size_t> got;
  while (auto f = src.next()) got.push_back(f->index);
  EXPECT_EQ(got, (std::vector<std::size_t>{2, 3, 4}));  // indices count the dropped frames
  EXPECT_EQ(code_of([&] { src.push(frame_of(4, 4, 0.0f)); }), ErrorCode::kInvalidInput);  // after close
}

TEST(PushedFrames, RejectNewestAndSizeChecks) {
  PushedFrameSource src(1, QueueOverflow::kRejectNewest);
  EXPECT_TRUE(src.push(frame_of(4, 4, 0.1f)).accepted);
  EXPECT_FALSE(src.push(frame_of(4, 4, 0.2f)).accepted);
  EXPECT_EQ(src.dropped(), 1u);
  EXPECT_EQ(code_of([&] { src.push(frame_of(5, 4, 0.1f)); }), ErrorCode::kInvalidInput);
  EXPECT_EQ(code_of([&] { src.push(Volume<float>{}); }), ErrorCode::kInvalidInput);
  EXPECT_NEAR(src.next()->grey.voxels()[0], 0.1f, 1e-7);
  EXPECT_EQ(code_of([] { PushedFrameSource bad(0); }), ErrorCode::kInvalidInput);
}

TEST(PushedFrames, AnEmptyOpenQueueReportsAStall) {
  VideoSourceOptions o;
  o.stall_timeout_s = 0.05;
  PushedFrameSource src(2, QueueOverflow::kDropOldest, o);
  EXPECT_EQ(code_of([&] { src.next(); }), ErrorCode::kUnavailable);
  // A producer thread feeding the consumer.
  std::thread producer([&] {
    for (int k = 0; k < 4; ++k) src.push(frame_of(4, 4, 0.5f));
    src.close();
  });
  std::size_t n = 0;
  for (;;) {
    std::optional<VideoFrame> f;
    try {
      f = src.next();
    } catch (const Error&) {
      continue;  // the producer had not started yet
    }
    if (!f) break;
    ++n;
  }
  producer.join();
  EXPECT_GE(n, 2u);  // at most 2 dropped through the queue of 2
  EXPECT_EQ(n + src.dropped(), 4u);
}

}  // namespace
}  // namespace mrnav::classify
