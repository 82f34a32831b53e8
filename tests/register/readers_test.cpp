// The scan readers against real files of others (../shared/data/afm, sem),
// with the values their READMEs and the source projects' own tests give.

#include <gtest/gtest.h>

#include <array>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "core/error.hpp"
#include "register/gwy_reader.hpp"
#include "register/nanoscope_reader.hpp"
#include "register/scan_reader.hpp"
#include "register/sem_tiff_reader.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::reg {
namespace {
namespace fs = std::filesystem;

TEST(GwyReader, GwyfileTestValuesOfItsSourceRepository) {
  MRNAV_REQUIRE_SHARED(path, "afm/gwyfile_test.gwy");
  const auto channels = read_gwy(path);
  ASSERT_EQ(channels.size(), 1u);
  const Scan& s = channels[0];
  EXPECT_EQ(s.channel, "Test");
  ASSERT_EQ(s.image.pixels.rows, 128);
  ASSERT_EQ(s.image.pixels.cols, 128);
  // tuxu/gwyfile's test: data[0][0] ~= 0.00082494, data[44][33] ~= 0.00085301 (row-major, rows = y);
  // quoted to 8 decimals, so +-0.5e-8 (plus float storage, relative 6e-8).
  EXPECT_NEAR(s.image.pixels.at<float>(0, 0), 0.00082494, 0.6e-8);
  EXPECT_NEAR(s.image.pixels.at<float>(44, 33), 0.00085301, 0.6e-8);
  // xreal = 128 without a lateral unit: no physical pixel size is claimed.
  EXPECT_EQ(s.image.geometry.pixel_width_m, 0.0);
}

TEST(GwyReader, TopostatsFilesHaveMetreSizesAndHeights) {
  MRNAV_REQUIRE_SHARED(square, "afm/topostats_file_square.gwy");
  MRNAV_REQUIRE_SHARED(landscape, "afm/topostats_file_landscape.gwy");
  const Scan sq = read_scan(square);
  EXPECT_EQ(sq.channel, "Left_Top_Right_Bottom");
  EXPECT_EQ(sq.value_unit, "m");
  EXPECT_EQ(sq.image.pixels.cols, 256);
  EXPECT_EQ(sq.image.pixels.rows, 256);
  EXPECT_NEAR(sq.image.geometry.pixel_width_m, 1e-6 / 256, 1e-20);  // xreal is stored as 1e-6 - 1 ulp-ish
  double lo = 0, hi = 0;
  cv::minMaxLoc(sq.image.pixels, &lo, &hi);
  // README: z from -2.8e-10 to 1.37e-9 m.
  EXPECT_NEAR(lo, -2.8e-10, 0.1e-10);
  EXPECT_NEAR(hi, 1.37e-9, 0.01e-9);
  const Scan ls = read_scan(landscape);
  EXPECT_EQ(ls.image.pixels.cols * ls.image.pixels.rows, 220 * 170);
  EXPECT_EQ(std::max(ls.image.pixels.cols, ls.image.pixels.rows), 220);
  EXPECT_NEAR(ls.image.geometry.pixel_width_m, 1e-6 / ls.image.pixels.cols, 1e-20);
}

TEST(NanoscopeReader, HeightScaledToMetres) {
  MRNAV_REQUIRE_SHARED(path, "afm/topostats_old_bruker.002");
  const Scan s = read_scan(path);
  EXPECT_EQ(s.modality, Modality::kAfm);
  EXPECT_EQ(s.value_unit, "m");
  ASSERT_EQ(s.image.pixels.rows, 256);
  ASSERT_EQ(s.image.pixels.cols, 256);
  EXPECT_DOUBLE_EQ(s.image.geometry.pixel_width_m, 15e-6 / 256);
  EXPECT_DOUBLE_EQ(s.image.geometry.pixel_height_m, 15e-6 / 256);
  // The first stored line (raw 2279, 2794, 3081, read with Python's struct here) is the
  // bottom row; Height = raw * 0.006713765 V/LSB * 15.068 nm/V (README). This reader
  // uses 439.9866 V / 2^16, 1.5e-5 relative from the rounded V/LSB: tolerance 1e-4 relative.
  const double expected[3] = {2279 * 0.006713765 * 15.068e-9, 2794 * 0.006713765 * 15.068e-9, 3081 * 0.006713765 * 15.068e-9};
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(s.image.pixels.at<float>(255, c), expected[c], 1e-4 * expected[c]);
}

TEST(NanoscopeReader, TruncatedFileIsDataLoss) {
  MRNAV_REQUIRE_SHARED(path, "afm/topostats_old_bruker.004");
  const fs::path cut = testing::scratch_dir() / "cut.004";
  std::ifstream in(path, std::ios::binary);
  std::string bytes(100000, '\0');
  in.read(bytes.data(), 100000);
  std::ofstream(cut, std::ios::binary).write(bytes.data(), 100000);
  try {
    read_scan(cut);
    FAIL() << "a truncated file was read";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kDataLoss);
    EXPECT_NE(std::string(e.what()).find("cut.004"), std::string::npos);
  }
}

TEST(SemTiffReader, FeiPixelSizeAndDataBarCropped) {
  MRNAV_REQUIRE_SHARED(path, "sem/rsciio_FEI-Helios-Ebeam-8bits.tif");
  const Scan s = read_scan(path);
  EXPECT_EQ(s.modality, Modality::kSem);
  EXPECT_EQ(s.image.pixels.cols, 512);
  EXPECT_EQ(s.image.pixels.rows, 442);  // [Image] ResolutionY; 471 TIFF rows
  EXPECT_EQ(s.cropped_rows, 29u);
  EXPECT_DOUBLE_EQ(s.image.geometry.pixel_width_m, 3.3724e-6);
  EXPECT_DOUBLE_EQ(s.image.geometry.pixel_height_m, 3.3724e-6);
}

TEST(SemTiffReader, ZeissPixelSizeFromStoredWidth) {
  MRNAV_REQUIRE_SHARED(small, "sem/rsciio_test_tiff_Zeiss_SEM_512pix.tif");
  MRNAV_REQUIRE_SHARED(large, "sem/rsciio_test_tiff_Zeiss_SEM_1k.tif");
  const Scan s = read_scan(small);
  EXPECT_EQ(s.modality, Modality::kSem);
  EXPECT_EQ(s.image.pixels.cols, 512);
  EXPECT_EQ(s.image.pixels.rows, 384);
  // rosettasciio expects 0.011649976 um; "Width = 5.965 um" / 512 rounds at the 4th digit.
  EXPECT_NEAR(s.image.geometry.pixel_width_m, 11.649976e-9, 1e-3 * 11.65e-9);
  const Scan l = read_scan(large);
  EXPECT_EQ(l.image.pixels.cols, 1024);
  EXPECT_EQ(l.image.pixels.rows, 768);  // Store resolution 1024 * 768: no bar to crop
  EXPECT_NEAR(l.image.geometry.pixel_width_m, 2.614514e-6, 1e-3 * 2.6145e-6);
  double lo = 0, hi = 0;
  cv::minMaxLoc(l.image.pixels, &lo, &hi);
  EXPECT_GT(hi - lo, 50.0);  // a real micrograph, not the palette indices of a blank frame
}

// A minimal little-endian 8-bit TIFF (32 x 24, strip of ramp values) carrying a
// Tescan tag 50431: blocks {uint32 size; uint16 type; text}, MAIN = 2, end = 0.
void write_tescan_tiff(const std::filesystem::path& path) {
  std::string main = "PixelSizeX=2.5e-08\r\nPixelSizeY=2.6e-08\r\nHV=10000\r\n";
  std::string tag;
  auto u32 = [](std::string& s, std::uint32_t v) { for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 255)); };
  auto u16 = [](std::string& s, std::uint16_t v) { s.push_back(static_cast<char>(v & 255)); s.push_back(static_cast<char>(v >> 8)); };
  u32(tag, static_cast<std::uint32_t>(main.size() + 2));
  u16(tag, 2);
  tag += main;
  u32(tag, 2);
  u16(tag, 0);
  const int w = 32, h = 24;
  std::string pixels;
  for (int i = 0; i < w * h; ++i) pixels.push_back(static_cast<char>(i % 251));
  const std::uint32_t pix_at = 8, tag_at = pix_at + w * h, ifd_at = tag_at + static_cast<std::uint32_t>(tag.size());
  std::string f = "II";
  u16(f, 42);
  u32(f, ifd_at);
  f += pixels + tag;
  const std::vector<std::array<std::uint32_t, 4>> entries = {{256, 3, 1, w}, {257, 3, 1, h}, {258, 3, 1, 8}, {259, 3, 1, 1},
                                                             {262, 3, 1, 1}, {273, 4, 1, pix_at}, {277, 3, 1, 1}, {278, 3, 1, h},
                                                             {279, 4, 1, w * h}, {50431, 1, static_cast<std::uint32_t>(tag.size()), tag_at}};
  u16(f, static_cast<std::uint16_t>(entries.size()));
  for (const auto& e : entries) {
    u16(f, static_cast<std::uint16_t>(e[0]));
    u16(f, static_cast<std::uint16_t>(e[1]));
    u32(f, e[2]);
    if (e[1] == 3) {
      u16(f, static_cast<std::uint16_t>(e[3]));
      u16(f, 0);
    } else {
      u32(f, e[3]);
    }
  }
  u32(f, 0);
  std::ofstream(path, std::ios::binary) << f;
}

TEST(SemTiffReader, TescanPixelSizeFromTheMainBlock) {
  const fs::path path = testing::scratch_dir() / "tescan.tif";
  write_tescan_tiff(path);
  const Scan s = read_scan(path);
  EXPECT_EQ(s.modality, Modality::kSem);
  EXPECT_EQ(s.image.pixels.cols, 32);
  EXPECT_EQ(s.image.pixels.rows, 24);
  EXPECT_DOUBLE_EQ(s.image.geometry.pixel_width_m, 2.5e-8);
  EXPECT_DOUBLE_EQ(s.image.geometry.pixel_height_m, 2.6e-8);
  EXPECT_FLOAT_EQ(s.image.pixels.at<float>(1, 3), 35.0f);  // the pixels decode too
}

TEST(ScanReader, CsvWithGivenPixelSize) {
  const fs::path dir = testing::scratch_dir();
  std::ofstream csv(dir / "h.csv");
  csv << "# height in m\n";
  for (int r = 0; r < 16; ++r) {
    for (int c = 0; c < 20; ++c) csv << (c ? (r % 2 ? ";" : ",") : "") << (r * 20 + c) * 1e-9;
    csv << "\n";
  }
  csv.close();
  const Scan s = read_scan(dir / "h.csv", {.pixel_size_m = 5e-9, .channel = ""});
  EXPECT_EQ(s.image.pixels.rows, 16);
  EXPECT_EQ(s.image.pixels.cols, 20);
  EXPECT_FLOAT_EQ(s.image.pixels.at<float>(3, 7), 67e-9f);
  EXPECT_DOUBLE_EQ(s.image.geometry.pixel_width_m, 5e-9);

  std::ofstream(dir / "ragged.csv") << "1,2,3\n4,5\n";
  try {
    read_height_csv(dir / "ragged.csv", 0.0);
    FAIL() << "a ragged table was read";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("ragged.csv:2"), std::string::npos) << e.what();
  }
}

TEST(ScanReader, SixteenAndThirtyTwoBitTiffKeepTheirValues) {
  const fs::path dir = testing::scratch_dir();
  cv::Mat u16(32, 40, CV_16U), f32(32, 40, CV_32F);
  for (int r = 0; r < 32; ++r)
    for (int c = 0; c < 40; ++c) {
      u16.at<std::uint16_t>(r, c) = static_cast<std::uint16_t>(1000 * r + c);
      f32.at<float>(r, c) = static_cast<float>(1e-9 * (r - c));
    }
  ASSERT_TRUE(cv::imwrite((dir / "h16.tif").string(), u16));
  ASSERT_TRUE(cv::imwrite((dir / "h32.tif").string(), f32));
  const Scan a = read_scan(dir / "h16.tif", {.pixel_size_m = 2e-8, .channel = ""});
  EXPECT_EQ(a.modality, Modality::kAfm);
  EXPECT_FLOAT_EQ(a.image.pixels.at<float>(31, 39), 31039.0f);
  EXPECT_DOUBLE_EQ(a.image.geometry.pixel_height_m, 2e-8);
  const Scan b = read_scan(dir / "h32.tif");
  EXPECT_FLOAT_EQ(b.image.pixels.at<float>(5, 30), static_cast<float>(1e-9 * -25));
  EXPECT_EQ(b.image.geometry.pixel_width_m, 0.0);
}

TEST(ScanReader, BadFilesAreRefusedNamingThem) {
  const fs::path dir = testing::scratch_dir();
  std::ofstream(dir / "junk.bin", std::ios::binary) << std::string("\x01\x02\x03\xff\xfe", 5);
  std::ofstream(dir / "tiny.csv") << "1,2\n3,4\n";
  std::ofstream(dir / "cut.gwy", std::ios::binary) << "GWYPGwyContainer";
  for (const char* name : {"junk.bin", "tiny.csv", "cut.gwy", "absent.tif"}) {
    SCOPED_TRACE(name);
    try {
      read_scan(dir / name);
      FAIL() << "read";
    } catch (const Error& e) {
      EXPECT_NE(exit_status(e.code()), 0);
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace mrnav::reg
