// libFuzzer target: OpenIGTLink bytes into mrnav's decoders (fuzz/igtl_decode_input.hpp).
// Build and run: docs/network.md, "Fuzzing".

#include <cstddef>
#include <cstdint>

#include "fuzz/igtl_decode_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  mrnav::fuzz::decode_input({data, size});
  return 0;
}
