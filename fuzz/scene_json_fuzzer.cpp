// libFuzzer target: bytes into mrnav's scene_json parser (fuzz/file_parser_input.hpp).
// Build and run: ./run fuzz (docs/reliability.md).

#include <cstddef>
#include <cstdint>

#include "fuzz/file_parser_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  mrnav::fuzz::parse_file_input(mrnav::fuzz::FileParser::kSceneJson, {data, size});
  return 0;
}
