// The OpenIGTLink fuzz target's kept corpus (fuzz/corpus/igtl_decode) replayed through the
// same decoding as the fuzzer (fuzz/igtl_decode_input.hpp), so CI -- which does not build
// the libFuzzer target -- runs every input the fuzzer found interesting, under ASan too.
// The seeds in it are the codec's own encoder output: they must still be what it writes,
// and each must decode.

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <map>

#include "fuzz/igtl_decode_input.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;

const fs::path kCorpus = fs::path(MRNAV_SOURCE_DIR) / "fuzz" / "corpus" / "igtl_decode";

std::vector<std::uint8_t> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(IgtlFuzzCorpus, SeedsAreTheEncodersOutputAndDecode) {
  for (const auto& [name, bytes] : fuzz::seed_messages()) {
    const fs::path f = kCorpus / ("seed_" + name + ".bin");
    ASSERT_TRUE(fs::exists(f)) << f << ": regenerate with make_igtl_corpus (docs/network.md, Fuzzing)";
    EXPECT_EQ(read_bytes(f), bytes) << f << ": the encoder's output changed; regenerate the seeds";
    const std::size_t decoded = fuzz::decode_input(bytes);
    if (name == "unknown_status") {
      EXPECT_EQ(decoded, 0u) << "an unknown type is dropped";
    } else if (name == "stream_frame_timing_image_ack") {
      EXPECT_EQ(decoded, 3u) << "three messages off the stream; as one message, the rest does not fit the first's STRING layout";
    } else {
      EXPECT_EQ(decoded, 2u) << name << ": through the connection and as one message";
    }
  }
}

// Found by the fuzzer: a JSON number beyond a double ("1e66027") made nlohmann throw out_of_range,
// which escaped json::parse_text's parse_error handler -- one STRING could end the scanner server.
TEST(IgtlFuzzCorpus, AJsonNumberOverflowIsRefusedAsBadInput) {
  const auto bytes = control::igtl::encode_message("STRING", "PROPULSION", control::igtl::encode_string(R"({"gradient_mT_per_m": [0, 1e66027, 0], "duration_ms": 5})"));
  try {
    json::parse_text(control::igtl::decode_string(control::igtl::decode_message(bytes)), "igtl PROPULSION");
    FAIL() << "parsed";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
  }
  EXPECT_NO_THROW(fuzz::decode_input(read_bytes(kCorpus / "regression_json_number_overflow.bin")));
}

TEST(IgtlFuzzCorpus, EveryKeptInputDecodesOrIsRefused) {
  std::size_t inputs = 0;
  for (const auto& e : fs::directory_iterator(kCorpus)) {
    if (!e.is_regular_file()) continue;
    ++inputs;
    // A value or mrnav::Error inside; an invariant broken (kInternal) or any other exception escapes here.
    EXPECT_NO_THROW(fuzz::decode_input(read_bytes(e.path()))) << e.path();
  }
  EXPECT_GE(inputs, fuzz::seed_messages().size());
}

}  // namespace
}  // namespace mrnav
