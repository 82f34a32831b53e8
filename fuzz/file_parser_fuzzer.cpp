// libFuzzer target: bytes into one of mrnav's file parsers (fuzz/file_parser_input.hpp), the one
// named by MRNAV_FUZZ_PARSER (fuzz/CMakeLists.txt builds one target per parser from this file).
// Build and run: ./run fuzz (docs/reliability.md).

#include <cstddef>
#include <cstdint>

#include "fuzz/file_parser_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  mrnav::fuzz::parse_file_input(mrnav::fuzz::FileParser::MRNAV_FUZZ_PARSER, {data, size});
  return 0;
}
