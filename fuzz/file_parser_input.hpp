#pragma once
// What the file-parser fuzz targets do with one input, shared with the gtest
// that replays their kept corpora in CI (tests/fuzz/file_fuzz_corpus_test.cpp):
// the bytes as a scene JSON, a Pulseq file, a Gwyddion .gwy, a NanoScope file, a
// scenario JSON, a classification pipeline JSON, a sweep JSON, a DICOM file (read as a series,
// pixels included), an SEM TIFF or an image for classify, through the same parser
// the CLI runs. The readers that take a path read the bytes from a scratch file. The contract (issue 25): a value
// or mrnav::Error with a message on one line -- any other exception, a
// sanitizer report or a crash escapes and is a finding.

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "classify/pipeline.hpp"
#include "core/json.hpp"
#include "mri/dicom_series.hpp"
#include "mri/pulseq_reader.hpp"
#include "register/gwy_reader.hpp"
#include "register/nanoscope_reader.hpp"
#include "register/sem_tiff_reader.hpp"
#include "runs/sweep_plan.hpp"
#include "sim/scene.hpp"
#include "tools/classify_input.hpp"
#include "tools/scenario.hpp"

namespace mrnav::fuzz {

enum class FileParser { kSceneJson, kPulseq, kGwy, kNanoscope, kScenarioJson, kPipelineJson, kDicom, kSemTiff, kClassifyImage, kSweepJson };

inline constexpr FileParser kFileParsers[] = {FileParser::kSceneJson,    FileParser::kPulseq,       FileParser::kGwy,
                                              FileParser::kNanoscope,    FileParser::kScenarioJson, FileParser::kPipelineJson,
                                              FileParser::kDicom,        FileParser::kSemTiff,      FileParser::kClassifyImage,
                                              FileParser::kSweepJson};

inline const char* corpus_name(FileParser p) {
  switch (p) {
    case FileParser::kSceneJson: return "scene_json";
    case FileParser::kPulseq: return "pulseq";
    case FileParser::kGwy: return "gwy";
    case FileParser::kNanoscope: return "nanoscope";
    case FileParser::kScenarioJson: return "scenario_json";
    case FileParser::kPipelineJson: return "pipeline_json";
    case FileParser::kDicom: return "dicom";
    case FileParser::kSemTiff: return "sem_tiff";
    case FileParser::kClassifyImage: return "classify_image";
    case FileParser::kSweepJson: return "sweep_json";
  }
  return "";
}

// The bytes as a file named by its extension, one per process (the readers that take a path).
inline std::filesystem::path scratch_file(std::string_view data, const char* extension) {
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() / ("mrnav-fuzz-" + std::to_string(::getpid()) + extension);
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(data.data(), static_cast<std::streamsize>(data.size()));
  return p;
}

// A sweep as `mrnav sweep` plans it, over the built-in parcours whatever its "scenario" names (a
// file's resolution is the command's), at most 64 runs so that an input stays fast, each run's
// scenario read as the command reads it.
inline void parse_sweep(std::string_view text) {
  static const json::Json base = json::parse_text(tools::default_scenario_text(), "parcours (built in)");
  const runs::SweepPlan plan = runs::plan_sweep(json::parse_text(text, "fuzz.json"), "fuzz.json", base, {"/scanner/seed", 1}, {64});
  for (const runs::SweepRun& r : plan.runs) tools::read_scenario(plan.scenario_of(r), "fuzz.json: run " + std::to_string(r.index));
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
      case FileParser::kScenarioJson: tools::read_scenario(json::parse_text(text, "fuzz.json"), "fuzz.json"); break;
      case FileParser::kPipelineJson: classify::Pipeline::from_json(json::parse_text(text, "fuzz.json"), "fuzz.json"); break;
      case FileParser::kDicom: mri::read_single_volume(scratch_file(text, ".dcm")); break;
      case FileParser::kSemTiff: reg::read_sem_tiff(scratch_file(text, ".tif")); break;
      case FileParser::kClassifyImage: tools::read_classify_input(scratch_file(text, ".png")); break;
      case FileParser::kSweepJson: parse_sweep(text); break;
    }
    return true;
  } catch (const Error& e) {
    if (std::string_view(e.what()).find('\n') != std::string_view::npos)
      throw std::logic_error(std::string("a refusal on several lines: ") + e.what());
    return false;
  }
}

}  // namespace mrnav::fuzz
