// Pulseq reader: every shared .seq file (Pulseq 1.2 to 1.5 from KomaMRI, pypulseq, Pulseq and
// JEMRIS) parses with the durations its authors state; legacy delays, labels, first/last of
// arbitrary gradients, signatures; malformed and truncated files fail naming the line.

#include "mri/pulseq_reader.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <regex>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "mri/cartesian_recon.hpp"
#include "mri/kspace_trajectory.hpp"
#include "mri/md5.hpp"
#include "mri/sequence_builders.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::mri {
namespace {
namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Block durations are sums of raster multiples (10 us); 1e-9 s is far below one raster step.
constexpr double kTimeTol_s = 1e-9;

TEST(Md5, Rfc1321TestSuite) {
  EXPECT_EQ(md5_hex(""), "d41d8cd98f00b204e9800998ecf8427e");
  EXPECT_EQ(md5_hex("a"), "0cc175b9c0f1b6a831c399e269772661");
  EXPECT_EQ(md5_hex("abc"), "900150983cd24fb0d6963f7d28e17f72");
  EXPECT_EQ(md5_hex("message digest"), "f96b697d7cb7938d525a2f31aaf161d0");
  EXPECT_EQ(md5_hex("abcdefghijklmnopqrstuvwxyz"), "c3fcd3d76192e4007dfb496cca67e13b");
  EXPECT_EQ(md5_hex("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789"),
            "d174ab98d277d9f5a5611c2c9f419d9f");
  EXPECT_EQ(md5_hex("12345678901234567890123456789012345678901234567890123456789012345678901234567890"),
            "57edf4a22be3c955ac49da2e2107b67a");
}

TEST(ShapeCompression, DecompressesAsTheSpecificationSays) {
  // Spec example: the differences 0 0.1 (x4 more) 0.25 ... a repeated value is followed by the run count.
  const std::vector<double> packed = {0.0, 0.1, 0.1, 2.0, 0.5};  // steps 0, 0.1 x4, 0.5
  const std::vector<double> w = decompress_shape(packed, 6);
  const std::vector<double> expected = {0.0, 0.1, 0.2, 0.3, 0.4, 0.9};
  ASSERT_EQ(w.size(), expected.size());
  for (std::size_t i = 0; i < w.size(); ++i) EXPECT_NEAR(w[i], expected[i], 1e-12);
  EXPECT_THROW(decompress_shape(packed, 7), std::invalid_argument);        // too few samples
  EXPECT_THROW(decompress_shape({1.0, 1.0}, 3), std::invalid_argument);    // run count missing
  EXPECT_THROW(decompress_shape({1.0, 1.0, -1.0}, 3), std::invalid_argument);
  EXPECT_THROW(decompress_shape({1.0, 1.0, 2.5}, 3), std::invalid_argument);
}

TEST(ShapeCompression, RoundTripsWithinTheQuantum) {
  std::vector<double> s;
  for (int i = 0; i < 300; ++i) s.push_back(i < 100 ? 1.0 : std::sin(0.01 * i));
  s.insert(s.end(), 50, 0.0);
  const std::vector<double> packed = compress_shape(s);
  EXPECT_LT(packed.size(), s.size());
  const std::vector<double> back = decompress_shape(packed, s.size());
  // Steps are quantised to 1e-7 without accumulation: each sample is within half a quantum.
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_NEAR(back[i], s[i], 0.51e-7) << i;
}

TEST(PulseqReader, EverySharedPulseqFileParses) {
  MRNAV_REQUIRE_SHARED(dir, "pulseq");
  const std::set<std::string> bad_signature = {"koma_v141_epi.seq", "koma_v141_gr-uniformly-shaped.seq"};
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".seq") continue;
    ++files;
    const std::string name = entry.path().filename().string();
    SCOPED_TRACE(name);
    PulseqReadReport report;
    Sequence seq;
    ASSERT_NO_THROW(seq = read_pulseq(entry.path(), &report));
    EXPECT_FALSE(seq.blocks.empty());
    if (report.has_signature) {  // braces: gtest macros hide an if
      EXPECT_EQ(report.signature_matches, bad_signature.count(name) == 0);
      EXPECT_EQ(report.signature_needed_newline, name == "koma_v121_gre_JEMRIS_legacy.seq");
    }
    if (const auto it = seq.definitions.find("TotalDuration"); it != seq.definitions.end()) {
      EXPECT_NEAR(seq.duration_s(), std::stod(it->second), 1e-6) << "TotalDuration";
    }
    // No event outlasts its block; RF shapes and their time axes agree.
    for (const Block& b : seq.blocks) {
      if (b.rf) {
        EXPECT_EQ(b.rf->magnitude.size(), b.rf->phase_rad.size());
        EXPECT_EQ(b.rf->magnitude.size(), b.rf->t_s.size());
        EXPECT_LE(b.rf->duration_s(), b.duration_s + kTimeTol_s);
      }
      for (int a = 0; a < 3; ++a) {
        if (b.gradient(a)) {
          EXPECT_LE(b.gradient(a)->duration_s(), b.duration_s + kTimeTol_s);
        }
      }
      if (b.adc) {
        EXPECT_LE(b.adc->duration_s(), b.duration_s + kTimeTol_s);
      }
    }
  }
  EXPECT_GE(files, 20u);
}

// pypulseq's own TSE was refused: its shapes, printed to 9 digits, join blocks
// 0.217 Hz/m (5 nT/m) apart, under the one-raster slew step pypulseq itself
// allows; its kz, zero up to that rounding (1e-3 /m), was read as 2 partitions
// of a 985 m slab.
TEST(PulseqReader, PypulseqTseJoinsWithinItsPrecisionAndIs2d) {
  MRNAV_REQUIRE_SHARED(path, "pulseq/pypulseq_v150_write_tse.seq");
  const Sequence seq = read_pulseq(path);
  EXPECT_NO_THROW(check_gradient_limits(seq, GradientLimits{}));
  const Encoding e = infer_encoding(seq, kspace_trajectory(seq));
  EXPECT_FALSE(e.is_3d());
  EXPECT_EQ(e.matrix[0], 64u);
  EXPECT_EQ(e.matrix[1], 64u);
  EXPECT_NEAR(e.fov_m[0], 0.256, 0.002);  // FOV 0.256 0.256 0.005 in its [DEFINITIONS]
  EXPECT_NEAR(e.fov_m[2], 0.005, 1e-9);
  // A real jump is still refused, to the digits that differ.
  Sequence broken = seq;
  for (Block& b : broken.blocks) {
    if (b.gradient(2) && b.gradient(2)->breakpoints().front().value_Hz_per_m != 0.0) {
      b.gz.reset();
      break;
    }
  }
  try {
    check_gradient_limits(broken, GradientLimits{});
    ADD_FAILURE() << "a gradient dropping to 0 was accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("mT/m at the block start"), std::string::npos) << error.what();
  }
}

TEST(PulseqReader, ShapeLengthsAndTimingOfKnownFiles) {
  MRNAV_REQUIRE_SHARED(gre15, "pulseq/koma_v151_gre.seq");
  const Sequence s15 = read_pulseq(gre15);
  EXPECT_EQ(s15.version_minor, 5);
  ASSERT_TRUE(s15.blocks[0].rf);
  const RfPulse& rf = *s15.blocks[0].rf;
  EXPECT_EQ(rf.magnitude.size(), 3000u);  // num_samples 3000 of shape 1
  EXPECT_NEAR(rf.shape_duration_s, 3e-3, kTimeTol_s);
  EXPECT_NEAR(rf.center_s, 1.5e-3, kTimeTol_s);  // v1.5 center column, 1500 us
  EXPECT_NEAR(rf.delay_s, 100e-6, kTimeTol_s);
  EXPECT_EQ(rf.use, 'e');
  EXPECT_NEAR(s15.blocks[0].duration_s, 3.19e-3, kTimeTol_s);
  ASSERT_TRUE(s15.blocks[3].adc);
  EXPECT_EQ(s15.blocks[3].adc->num_samples, 128u);
  EXPECT_NEAR(s15.blocks[3].adc->dwell_s, 25e-6, 1e-15);
  EXPECT_NEAR(s15.blocks[5].rf->phase_offset_rad, 2.04204, 1e-12);
  EXPECT_NEAR(s15.duration_s(), 1.536, 1e-9);

  // The same GRE in v1.4.1 layout: same first block.
  MRNAV_REQUIRE_SHARED(gre14, "pulseq/koma_v141_gre.seq");
  const Sequence s14 = read_pulseq(gre14);
  EXPECT_EQ(s14.blocks[0].rf->magnitude.size(), 3000u);
  EXPECT_NEAR(s14.blocks[0].rf->center_s, 1.5e-3, 1e-6);  // derived from the peak of the shape
  EXPECT_NEAR(s14.duration_s(), 3.072, 1e-9);

  // Time-shaped gradient: samples at 0, 1, 3, ... 18 gradient rasters.
  MRNAV_REQUIRE_SHARED(gts, "pulseq/koma_v141_gr-time-shaped.seq");
  const Sequence st = read_pulseq(gts);
  const Gradient& g = *st.blocks[0].gx;
  EXPECT_TRUE(g.time_shaped);
  ASSERT_EQ(g.t_s.size(), 10u);
  EXPECT_NEAR(g.t_s[2], 30e-6, 1e-12);
  EXPECT_NEAR(g.shape_duration_s, 180e-6, 1e-12);
  EXPECT_NEAR(st.duration_s(), 180e-6, kTimeTol_s);

  MRNAV_REQUIRE_SHARED(rts, "pulseq/koma_v141_rf-time-shaped.seq");
  const Sequence sr = read_pulseq(rts);
  EXPECT_TRUE(sr.blocks[0].rf->time_shaped);
  EXPECT_NEAR(sr.blocks[0].rf->shape_duration_s, 100e-6, 1e-12);
}

TEST(PulseqReader, JemrisExportsHaveTheirStatedDurations) {
  struct Case {
    const char* name;
    double duration_s;
    std::size_t samples;
  };
  for (const Case c : {Case{"gre_disc", 2.4, 2304}, Case{"gre_sphere", 2.4, 2304}, Case{"se_sphere", 19.2, 2304},
                       Case{"bssfp_offres", 0.7425, 2304}, Case{"timing_gre64", 3.2, 4096}}) {
    SCOPED_TRACE(c.name);
    MRNAV_REQUIRE_SHARED(file, std::string("jemris/") + c.name + "/sequence.seq");
    PulseqReadReport report;
    const Sequence s = read_pulseq(file, &report);
    EXPECT_TRUE(report.signature_matches);
    EXPECT_NEAR(s.duration_s(), c.duration_s, 1e-9);
    EXPECT_EQ(s.sample_count(), c.samples);
    // JEMRIS hard pulses: 100 or 200 samples of 1.0 (compressed "1 0 0 97").
    for (const Block& b : s.blocks) {
      if (!b.rf) continue;
      EXPECT_TRUE(b.rf->magnitude.size() == 100 || b.rf->magnitude.size() == 200);
      for (double m : b.rf->magnitude) EXPECT_DOUBLE_EQ(m, 1.0);
    }
  }
}

TEST(PulseqReader, LegacyDelaysGiveBlockDurations) {
  MRNAV_REQUIRE_SHARED(file, "pulseq/koma_v131_fid_legacy_delays.seq");
  const Sequence s = read_pulseq(file);
  ASSERT_EQ(s.blocks.size(), 8u);
  EXPECT_NEAR(s.blocks[0].duration_s, 100e-6 + 130e-6, kTimeTol_s);  // RF delay + 130 samples
  EXPECT_NEAR(s.blocks[1].duration_s, 20e-3, kTimeTol_s);            // delay 1
  EXPECT_NEAR(s.blocks[2].duration_s, 3240e-6, kTimeTol_s);      // delay 2 outlasts the ADC (3220 us)
  EXPECT_NEAR(s.blocks[3].duration_s, 1.0, kTimeTol_s);
  EXPECT_NEAR(s.duration_s(), 2 * (20e-3 + 230e-6 + 3240e-6 + 1.0), 1e-9);
  // v1.3 shapes are compressed even when as long as the samples: 100 ones then 30 zeros.
  const RfPulse& rf = *s.blocks[0].rf;
  ASSERT_EQ(rf.magnitude.size(), 130u);
  EXPECT_DOUBLE_EQ(rf.magnitude[99], 1.0);
  EXPECT_DOUBLE_EQ(rf.magnitude[100], 0.0);
  EXPECT_EQ(s.blocks[2].adc->num_samples, 256u);

  MRNAV_REQUIRE_SHARED(v12, "pulseq/koma_v121_gre_JEMRIS_legacy.seq");
  const Sequence s12 = read_pulseq(v12);
  EXPECT_EQ(s12.version_minor, 2);
  EXPECT_EQ(s12.sample_count(), 32u * 32u);
  EXPECT_NEAR(s12.blocks[1].duration_s, 3690e-6, kTimeTol_s);
}

TEST(PulseqReader, LabelsFollowTheExtensionLists) {
  MRNAV_REQUIRE_SHARED(file, "pulseq/koma_v140_label_test.seq");
  const Sequence s = read_pulseq(file);
  ASSERT_EQ(s.blocks.size(), 6u);
  auto text = [](const Block& b) {
    std::string t;
    for (const Label& l : b.labels) t += (l.op == Label::Op::kSet ? "set " : "inc ") + l.name + "=" + std::to_string(l.value) + ";";
    return t;
  };
  EXPECT_EQ(text(s.blocks[0]), "set REV=0;set ECO=0;");
  EXPECT_EQ(text(s.blocks[1]), "inc LIN=1;set ECO=0;");
  EXPECT_EQ(text(s.blocks[2]), "inc LIN=1;set ECO=2;");
  EXPECT_EQ(text(s.blocks[5]), "set ECO=1;set LIN=0;");
  EXPECT_DOUBLE_EQ(s.duration_s(), 0.0);

  MRNAV_REQUIRE_SHARED(gre, "pulseq/pulseq_v151_legacy_gre.seq");
  const Sequence g = read_pulseq(gre);
  std::size_t lin = 0;
  for (const Block& b : g.blocks)
    for (const Label& l : b.labels) lin += l.name == "LIN";
  EXPECT_GT(lin, 0u);
}

// A minimal v1.4 file around the given sections.
std::string v14(const std::string& blocks, const std::string& rest) {
  return "[VERSION]\nmajor 1\nminor 4\nrevision 1\n\n[DEFINITIONS]\nGradientRasterTime 1e-05\n\n[BLOCKS]\n" + blocks +
         "\n" + rest;
}

TEST(PulseqReader, FirstLastOfUniformGradientsAsPulseqDerivesThem) {
  // Block 1 ramps up (raster centres 0.5, 1, 1) and ends at its block's end on 1; block 2
  // continues (1, 1, 0.5) down to 0. The edges are restored by e[k+1] = 2 w[k] - e[k].
  const std::string text = v14("1 3 0 1 0 0 0 0\n2 3 0 2 0 0 0 0\n3 5 0 2 0 0 0 0",
                               "[GRADIENTS]\n1 1000 1 0 0\n2 1000 2 0 0\n\n[SHAPES]\n"
                               "shape_id 1\nnum_samples 3\n0.5\n1\n1\n\nshape_id 2\nnum_samples 3\n1\n1\n0.5\n");
  const Sequence s = read_pulseq_text(text, "mem.seq");
  EXPECT_NEAR(s.blocks[0].gx->first, 0.0, 1e-12);
  EXPECT_NEAR(s.blocks[0].gx->last, 1.0, 1e-12);
  EXPECT_NEAR(s.blocks[1].gx->first, 1.0, 1e-12);
  EXPECT_NEAR(s.blocks[1].gx->last, 0.0, 1e-12);
  // Block 2's gradient ends on 0 anyway; block 3 holds it shorter than the block: first 0 again.
  EXPECT_NEAR(s.blocks[2].gx->first, 0.0, 1e-12);
  // Area of block 1 through the breakpoints (0,0) (5us,0.5) (15us,1) (25us,1) (30us,1):
  // 1000 Hz/m * (5*0.25 + 10*0.75 + 10*1 + 5*1) us.
  EXPECT_NEAR(s.blocks[0].gx->area_Hz_s_per_m(), 1000.0 * 23.75e-6, 1e-12);

  MRNAV_REQUIRE_SHARED(file, "pulseq/koma_v141_gr-uniformly-shaped.seq");
  const Sequence u = read_pulseq(file);
  for (const Block& b : u.blocks) {
    EXPECT_NEAR(b.gx->first, 0.0, 1e-9);
    EXPECT_NEAR(b.gx->last, 0.0, 1e-9);  // symmetric half-sine restored to 0 at both ends
  }
}

TEST(PulseqReader, SignatureMismatchIsAWarning) {
  MRNAV_REQUIRE_SHARED(file, "pulseq/koma_v141_fid.seq");
  std::string text = slurp(file);
  PulseqReadReport ok;
  read_pulseq_text(text, "fid.seq", &ok);
  EXPECT_TRUE(ok.signature_matches);
  EXPECT_TRUE(ok.warnings.empty());
  const auto pos = text.find("Name fid");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 8, "Name fix");
  PulseqReadReport edited;
  EXPECT_NO_THROW(read_pulseq_text(text, "fid.seq", &edited));
  EXPECT_TRUE(edited.has_signature);
  EXPECT_FALSE(edited.signature_matches);
  ASSERT_EQ(edited.warnings.size(), 1u);
  EXPECT_NE(edited.warnings[0].find("md5"), std::string::npos);
}

void expect_error_at(const std::string& text, const std::string& where_line, const std::string& what) {
  try {
    read_pulseq_text(text, "bad.seq");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(where_line, 0), 0u) << m;
    EXPECT_NE(m.find(what), std::string::npos) << m;
  }
}

TEST(PulseqReader, RefusesBrokenFilesNamingFileAndLine) {
  const std::string shapes = "[SHAPES]\nshape_id 1\nnum_samples 2\n1\n1\n";
  const std::string good = v14("1 10 1 0 0 0 0 0", "[RF]\n1 100 1 1 0 0 0 0\n" + shapes);
  EXPECT_NO_THROW(read_pulseq_text(good, "good.seq"));
  // The block is line 10 (see v14()); [RF] heads line 11, its row is line 12, shape_id is line 14.
  expect_error_at(v14("1 10 2 0 0 0 0 0", "[RF]\n1 100 1 1 0 0 0 0\n" + shapes), "bad.seq:10:", "RF 2");
  expect_error_at(v14("1 10 1 0 0 0 0", "[RF]\n1 100 1 1 0 0 0 0\n" + shapes), "bad.seq:10:", "7 fields");
  expect_error_at(v14("1 1x 1 0 0 0 0 0", "[RF]\n1 100 1 1 0 0 0 0\n" + shapes), "bad.seq:10:", "1x");
  expect_error_at(v14("1 10 1 0 0 0 0 0", "[RF]\n1 1e0q0 1 1 0 0 0 0\n" + shapes), "bad.seq:12:", "RF amplitude");
  expect_error_at(v14("1 10 1 0 0 0 0 0", "[RF]\n1 100 1 3 0 0 0 0\n" + shapes), "bad.seq:12:", "shape 3");
  expect_error_at(v14("1 0 1 0 0 0 0 0", "[RF]\n1 100 1 1 0 0 0 0\n" + shapes), "bad.seq:10:", "lasts");
  expect_error_at(v14("2 10 1 0 0 0 0 0", "[RF]\n1 100 1 1 0 0 0 0\n" + shapes), "bad.seq:10:", "block number");
  // Truncated shape: num_samples 2 but the data gives 1.
  expect_error_at(v14("1 10 1 0 0 0 0 0", "[RF]\n1 100 1 1 0 0 0 0\n[SHAPES]\nshape_id 1\nnum_samples 3\n1\n1\n"),
                  "bad.seq:14:", "run count");
  expect_error_at("[VERSION]\nmajor 1\nminor 4\nrevision 1\n", "bad.seq:", "no [BLOCKS]");
  expect_error_at("[BLOCKS]\n1 1 0 0 0 0 0 0\n", "bad.seq:", "no [VERSION]");
  expect_error_at("[VERSION]\nmajor 1\nminor 1\nrevision 0\n[BLOCKS]\n", "bad.seq:1:", "not supported");
  expect_error_at("garbage\n[VERSION]\n", "bad.seq:1:", "before any");
  expect_error_at(v14("1 10 0 0 0 0 0 0", "[DELAYS]\n1 10\n"), "bad.seq:11:", "[DELAYS]");
  expect_error_at(v14("1 10 0 0 0 0 0 3", "[EXTENSIONS]\n3 1 1 0\n"), "bad.seq:12:", "extension type 1");
}

TEST(PulseqReader, TruncatedRealFilesFailWithALineNumber) {
  MRNAV_REQUIRE_SHARED(file, "pulseq/koma_v141_gre.seq");
  const std::string text = slurp(file);
  const std::regex line_number(R"(^gre\.seq:\d+: )");
  std::size_t refused = 0;
  for (double fraction : {0.05, 0.2, 0.5, 0.8, 0.95, 0.999}) {
    // Cut mid-line (not at a newline): a real truncation.
    std::size_t cut = static_cast<std::size_t>(fraction * static_cast<double>(text.size()));
    while (cut > 0 && (text[cut - 1] == '\n' || text[cut] == '\n')) --cut;
    try {
      read_pulseq_text(text.substr(0, cut), "gre.seq");
    } catch (const Error& e) {
      ++refused;
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
      EXPECT_TRUE(std::regex_search(std::string(e.what()), line_number)) << fraction << ": " << e.what();
    }
  }
  // Cuts inside [SIGNATURE] (0.999) lose only the hash: the content is complete, so that one may read.
  EXPECT_GE(refused, 5u);
}

TEST(PulseqReader, DamagedFilesGiveAnErrorOrASequenceNeverACrash) {
  // Every shared file cut at 10 places and with 10 single characters replaced (fixed seed):
  // each reading either succeeds or throws mrnav::Error kInvalidInput with a location.
  MRNAV_REQUIRE_SHARED(dir, "pulseq");
  std::mt19937 rng(20261213);
  std::size_t refused = 0, read = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".seq") continue;
    const std::string text = slurp(entry.path());
    std::uniform_int_distribution<std::size_t> pos(0, text.size() - 1);
    std::vector<std::string> damaged;
    for (int i = 0; i < 10; ++i) damaged.push_back(text.substr(0, pos(rng)));
    for (int i = 0; i < 10; ++i) {
      std::string t = text;
      t[pos(rng)] = "x9-. \n#["[i % 8];
      damaged.push_back(std::move(t));
    }
    for (const std::string& t : damaged) {
      try {
        read_pulseq_text(t, "damaged.seq");
        ++read;
      } catch (const Error& e) {
        ++refused;
        EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
        EXPECT_EQ(std::string(e.what()).rfind("damaged.seq:", 0), 0u) << e.what();
      }
    }
  }
  EXPECT_GT(refused, 0u);
  EXPECT_GT(read, 0u);  // e.g. a changed comment or signature
}

TEST(PulseqReader, MissingFileIsNotFound) {
  try {
    read_pulseq("/nonexistent/x.seq");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNotFound);
  }
}

}  // namespace
}  // namespace mrnav::mri
