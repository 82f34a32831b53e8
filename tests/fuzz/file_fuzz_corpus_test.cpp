// The file-parser fuzz targets' kept corpora (fuzz/corpus/NAME, fuzz/file_parser_input.hpp)
// replayed through the same parsing as the fuzzers (fuzz/file_parser_input.hpp), so CI -- which
// does not build the libFuzzer targets -- runs every input they kept, under ASan too. Seeds
// (seed_*: mrnav's own outputs, or hand-made files of the format) must be accepted; the
// findings (regression_*) must be refused with mrnav::Error; a crash the fuzzer found (crash_*,
// e.g. a .gwy double array of length 0 passed a null pointer to memcpy: UBSan) may be either,
// and the ASan+UBSan suite catches it coming back; nothing else may escape.

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "fuzz/file_parser_input.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;

std::vector<std::uint8_t> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class FileFuzzCorpus : public ::testing::TestWithParam<fuzz::FileParser> {};

TEST_P(FileFuzzCorpus, EveryKeptInputIsAValueOrAClearRefusal) {
  const fs::path corpus = fs::path(MRNAV_SOURCE_DIR) / "fuzz" / "corpus" / fuzz::corpus_name(GetParam());
  std::size_t seeds = 0, inputs = 0;
  for (const auto& e : fs::directory_iterator(corpus)) {
    const std::string name = e.path().filename().string();
    SCOPED_TRACE(name);
    ++inputs;
    bool accepted = false;
    ASSERT_NO_THROW(accepted = fuzz::parse_file_input(GetParam(), read_bytes(e.path())));
    if (name.rfind("seed_", 0) == 0) {
      ++seeds;
      EXPECT_TRUE(accepted) << "a seed must parse";
    }
    if (name.rfind("regression_", 0) == 0) {
      EXPECT_FALSE(accepted) << "a finding must be refused";
    }
  }
  EXPECT_GE(seeds, 1u) << corpus;
  EXPECT_GE(inputs, seeds);
}

INSTANTIATE_TEST_SUITE_P(Parsers, FileFuzzCorpus,
                         ::testing::ValuesIn(fuzz::kFileParsers),
                         [](const ::testing::TestParamInfo<fuzz::FileParser>& p) { return std::string(fuzz::corpus_name(p.param)); });

}  // namespace
}  // namespace mrnav
