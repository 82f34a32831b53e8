// The table of sequence kinds, walked: each row's builder builds a small 2D acquisition with its
// defaults, build_sequence by name is that builder, the DICOM record follows the row's contrast
// class, and unknown names are refused listing the rows.

#include <gtest/gtest.h>

#include <set>

#include "core/error.hpp"
#include "mri/acquisition_record.hpp"
#include "mri/sequence_kind.hpp"

namespace mrnav::mri {
namespace {

SequenceParams small_params(const SequenceKindInfo& k) {
  SequenceParams p;
  p.encoding.matrix = {32, 32, 1};
  p.encoding.fov_m = {0.096, 0.096, 0.005};
  p.encoding.slice_thickness_m = 0.005;
  p.te_s = k.default_te_s;
  p.tr_s = k.default_tr_s;
  return p;
}

TEST(SequenceKindTable, EveryRowBuildsAndIsFoundByItsName) {
  std::set<std::string> names;
  std::set<SequenceKind> kinds;
  for (const SequenceKindInfo& k : sequence_kinds()) {
    EXPECT_TRUE(names.insert(k.name).second) << k.name;
    EXPECT_TRUE(kinds.insert(k.kind).second) << k.name;
    EXPECT_EQ(find_sequence_kind(k.name), &k);
    EXPECT_EQ(&sequence_kind(k.kind), &k);
    EXPECT_FALSE(k.doc.empty()) << k.name;
    const BuiltSequence built = k.build(small_params(k));
    EXPECT_GT(built.sequence.blocks.size(), 0u) << k.name;
    EXPECT_EQ(build_sequence(k.name, small_params(k)).sequence.blocks.size(), built.sequence.blocks.size()) << k.name;
    if (k.default_te_s > 0) {
      EXPECT_NEAR(built.te_s, k.default_te_s, 1e-5) << k.name;  // on the 10 us raster
    }
    if (k.default_tr_s > 0) {
      EXPECT_NEAR(built.tr_s, k.default_tr_s, 1e-5) << k.name;
    }
    DicomMetadata meta;
    record_acquisition(k.name, built, built.tr_s, meta);
    EXPECT_EQ(meta.scanning_sequence, k.spin_echo ? "SE" : "GR") << k.name;
    EXPECT_EQ(meta.echo_pulse_sequence, k.spin_echo ? "SPIN" : "GRADIENT") << k.name;
    EXPECT_EQ(meta.sequence_name, k.name);
  }
  EXPECT_EQ(sequence_kinds().size(), 4u);
}

TEST(SequenceKindTable, UnknownNamesAreRefusedListingTheKinds) {
  EXPECT_EQ(find_sequence_kind("epi"), nullptr);
  try {
    build_sequence("epi", {});
    FAIL() << "epi built";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_STREQ(e.what(), "sequence \"epi\": expected gre, se, ssfse or bssfp (or a .seq file)");
  }
  DicomMetadata meta;
  record_acquisition("my.seq", build_sequence("gre", small_params(sequence_kind("gre"))), 0.1, meta);
  EXPECT_EQ(meta.scanning_sequence, "RM");  // research mode: not one of the builders
}

}  // namespace
}  // namespace mrnav::mri
