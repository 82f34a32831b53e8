#pragma once
// What the file-parser fuzz targets do with one input, shared with the gtest
// that replays their kept corpora in CI (tests/register/file_fuzz_corpus_test.cpp):
// the bytes as a scene JSON, a Pulseq file, a Gwyddion .gwy or a NanoScope
// file, through the same parser the CLI runs. The contract (issue 25): a value
// or mrnav::Error with a message on one line -- any other exception, a
// sanitizer report or a crash escapes and is a finding.

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "core/json.hpp"
#include "mri/pulseq_reader.hpp"
#include "register/gwy_reader.hpp"
#include "register/nanoscope_reader.hpp"
#include "sim/scene.hpp"

namespace mrnav::fuzz {

enum class FileParser { kSceneJson, kPulseq, kGwy, kNanoscope };

inline const char* corpus_name(FileParser p) {
  switch (p) {
    case FileParser::kSceneJson: return "scene_json";
    case FileParser::kPulseq: return "pulseq";
    case FileParser::kGwy: return "gwy";
    case FileParser::kNanoscope: return "nanoscope";
  }
  return "";
}

// True when the parser accepted the input, false when it refused it with mrnav::Error.
inline bool parse_file_input(FileParser parser, std::span<const std::uint8_t> data) {
  const std::string_view text(reinterpret_cast<const char*>(data.data()), data.size());
  try {
    switch (parser) {
      case FileParser::kSceneJson: sim::read_scene(json::parse_text(text, "fuzz.json"), "fuzz.json"); break;
      case FileParser::kPulseq: mri::read_pulseq_text(text, "fuzz.seq"); break;
      case FileParser::kGwy: reg::parse_gwy({text.begin(), text.end()}, "fuzz.gwy"); break;
      case FileParser::kNanoscope: reg::parse_nanoscope_height({text.begin(), text.end()}, "fuzz.spm"); break;
    }
    return true;
  } catch (const Error& e) {
    if (std::string_view(e.what()).find('\n') != std::string_view::npos)
      throw std::logic_error(std::string("a refusal on several lines: ") + e.what());
    return false;
  }
}

}  // namespace mrnav::fuzz
