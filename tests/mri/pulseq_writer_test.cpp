// Pulseq writer: every shared file read, written (1.5.0 and 1.4.2) and read back gives the same
// blocks, durations, amplitudes and shapes to the printed precision, with a valid md5 signature.

#include "mri/pulseq_writer.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"
#include "mri/pulseq_reader.hpp"
#include "tests/mri/sequence_compare.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::mri {
namespace {
namespace fs = std::filesystem;

std::vector<fs::path> shared_sequences() {
  std::vector<fs::path> files;
  if (const fs::path dir = testing::shared_data("pulseq"); !dir.empty())
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".seq") files.push_back(e.path());
  if (const fs::path dir = testing::shared_data("jemris"); !dir.empty())
    for (const auto& e : fs::directory_iterator(dir))
      if (fs::exists(e.path() / "sequence.seq")) files.push_back(e.path() / "sequence.seq");
  return files;
}

TEST(PulseqWriter, SharedFilesRoundTripInVersion15) {
  const std::vector<fs::path> files = shared_sequences();
  if (files.empty()) GTEST_SKIP() << "no shared .seq files under " << testing::shared_data_dir();
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.string());
    const Sequence original = read_pulseq(f);
    const std::string text = write_pulseq_text(original);
    PulseqReadReport report;
    const Sequence back = read_pulseq_text(text, "written.seq", &report);
    EXPECT_TRUE(report.has_signature);
    EXPECT_TRUE(report.signature_matches);
    EXPECT_FALSE(report.signature_needed_newline);
    EXPECT_TRUE(report.warnings.empty()) << report.warnings.front();
    EXPECT_EQ(back.version_minor, 5);
    expect_same_sequence(original, back, /*compare_first_last=*/true);
  }
}

TEST(PulseqWriter, SharedFilesRoundTripInVersion142) {
  const std::vector<fs::path> files = shared_sequences();
  if (files.empty()) GTEST_SKIP() << "no shared .seq files under " << testing::shared_data_dir();
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.string());
    const Sequence original = read_pulseq(f);
    PulseqReadReport report;
    const Sequence back = read_pulseq_text(write_pulseq_text(original, {.version_minor = 4}), "written.seq", &report);
    EXPECT_TRUE(report.signature_matches);
    EXPECT_EQ(back.version_minor, 4);
    EXPECT_EQ(back.version_revision, 2);
    // 1.4 does not store first/last nor the RF centre: compared where the 1.4 reader derives them
    // from the same rule (sources before 1.5), skipped for 1.5 sources.
    expect_same_sequence(original, back, original.version_minor < 5);
  }
}

TEST(PulseqWriter, CompressesAndDeduplicates) {
  MRNAV_REQUIRE_SHARED(file, "pulseq/koma_v141_gre.seq");
  const Sequence s = read_pulseq(file);
  const std::string text = write_pulseq_text(s);
  // 3000-sample sinc, its phase (constant: 3 numbers), and RF spoiling phases in [RF] rows, not in shapes.
  std::size_t shape_count = 0;
  for (std::size_t p = text.find("shape_id"); p != std::string::npos; p = text.find("shape_id", p + 1)) ++shape_count;
  EXPECT_LE(shape_count, 3u);
  EXPECT_LT(text.size(), 88842u);  // smaller than the MATLAB file it came from
}

TEST(PulseqWriter, WritesIntoPlaceAndReadsBack) {
  MRNAV_REQUIRE_SHARED(file, "pulseq/koma_v140_label_test.seq");
  const Sequence s = read_pulseq(file);
  const fs::path out = testing::scratch_dir() / "sub" / "labels.seq";
  write_pulseq(s, out);
  const Sequence back = read_pulseq(out);
  expect_same_sequence(s, back, true);
}

TEST(PulseqWriter, RefusesWhatPulseqCannotHold) {
  Sequence s;
  s.blocks.emplace_back();
  s.blocks[0].duration_s = 12.5e-6;  // not on the 10 us block raster
  try {
    write_pulseq_text(s);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("block 1"), std::string::npos) << e.what();
  }
  s.blocks[0].duration_s = 10e-6;
  RfPulse rf;
  rf.magnitude = {1.0, 1.0};
  rf.phase_rad = {0.0};
  rf.t_s = {0.5e-6, 1.5e-6};
  s.blocks[0].rf = rf;
  EXPECT_THROW(write_pulseq_text(s), Error);
  EXPECT_THROW(write_pulseq_text(Sequence{}, {.version_minor = 3}), Error);
}

}  // namespace
}  // namespace mrnav::mri
