// Writes the seed corpus of the OpenIGTLink fuzz target: mrnav's encoder's own messages
// (fuzz/igtl_decode_input.hpp, seed_messages()) as FOLDER/seed_<name>.bin.

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "fuzz/igtl_decode_input.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_igtl_corpus FOLDER\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  for (const auto& [name, bytes] : mrnav::fuzz::seed_messages()) {
    std::ofstream out(dir / ("seed_" + name + ".bin"), std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  return 0;
}
