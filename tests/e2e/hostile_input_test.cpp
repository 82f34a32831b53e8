// Hostile inputs through the real CLI, as the mutation fuzzer fed them: each
// is refused with exit status 2 and one short line on stderr that names the
// file, without a dependency's text (nlohmann's "[json.exception...]",
// "stoi"), and without a crash. The inputs are the fuzzer's findings,
// minimised: deep nesting, wrong types, a negative NanoScope data offset, a
// .gwy nested 10^5 deep.

#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dctk.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "mri/dicom_writer.hpp"
#include "mri/phantom_volume.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using testing::mrnav_cmd;
using testing::quoted;
using testing::run_command;

void write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The refusal's shape (issue 25, "one error vocabulary at the edge").
void expect_refusal(const std::string& args, const fs::path& file, const std::string& says) {
  SCOPED_TRACE(args);
  const auto r = run_command(mrnav_cmd(args));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.rfind("mrnav: error: ", 0), 0u) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line: " << r.err;
  EXPECT_LT(r.err.size(), 300u) << r.err;
  EXPECT_NE(r.err.find(file.filename().string()), std::string::npos) << "file not named: " << r.err;
  EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
  for (const char* internal : {"json.exception", "stoi", "stod", "basic_string", "std::"})
    EXPECT_EQ(r.err.find(internal), std::string::npos) << "dependency text: " << r.err;
}

std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string deep_array(std::size_t depth) { return std::string(depth, '[') + std::string(depth, ']'); }

TEST(HostileInput, SceneJson) {
  const fs::path dir = testing::scratch_dir();
  const auto config = run_command(mrnav_cmd("scan --print-default-config"));
  ASSERT_EQ(config.exit_code, 0);
  // The scene's first "center_mm" value (an array over several lines) replaced by one nested 10^5 deep.
  const std::string scene = config.out;
  const auto key = scene.find("\"center_mm\": [");
  ASSERT_NE(key, std::string::npos);
  const auto open = scene.find('[', key), close = scene.find(']', key);
  const std::string deep = scene.substr(0, open) + deep_array(100000) + scene.substr(close + 1);
  write_file(dir / "deep.json", deep);
  expect_refusal("scan " + quoted(dir / "deep.json") + " --out " + quoted(dir / "o1"), dir / "deep.json",
                 "bodies[0].center_mm: nesting deeper than 64");
  write_file(dir / "type.json", replace_once(scene, "\"pd\": 0.8", "\"pd\": false"));
  expect_refusal("scan " + quoted(dir / "type.json") + " --out " + quoted(dir / "o2"), dir / "type.json",
                 "bodies[0].material.pd: expected a number, got false");
  write_file(dir / "t2star.json", replace_once(scene, "\"t2star_ms\": 28.0", "\"t2star_ms\": -5"));
  expect_refusal("scan " + quoted(dir / "t2star.json") + " --out " + quoted(dir / "o3"), dir / "t2star.json",
                 "t2star_ms: must be a positive number");
  write_file(dir / "cut.json", scene.substr(0, scene.size() / 2));
  expect_refusal("scan " + quoted(dir / "cut.json") + " --out " + quoted(dir / "o4"), dir / "cut.json", "not valid JSON at line");
  EXPECT_FALSE(fs::exists(dir / "o1") || fs::exists(dir / "o2") || fs::exists(dir / "o3") || fs::exists(dir / "o4"));
}

TEST(HostileInput, ScenarioJson) {
  const fs::path dir = testing::scratch_dir();
  const auto config = run_command(mrnav_cmd("simulate --print-default-scenario"));
  ASSERT_EQ(config.exit_code, 0);
  const std::string scenario = config.out;
  const auto key = scenario.find("\"waypoints_mm\": [");
  ASSERT_NE(key, std::string::npos);
  const auto open = scenario.find('[', key);
  write_file(dir / "deep.json", scenario.substr(0, open) + deep_array(200000) + ", " + scenario.substr(open + 1));
  expect_refusal("simulate " + quoted(dir / "deep.json") + " --out " + quoted(dir / "o1") + " -q", dir / "deep.json",
                 "navigator.waypoints_mm: nesting deeper than 64");
  write_file(dir / "string.json", scenario.substr(0, open) + "\"" + std::string(5000, ']') + "\"" + scenario.substr(open));
  const auto r = run_command(mrnav_cmd("simulate " + quoted(dir / "string.json") + " --out " + quoted(dir / "o2") + " -q"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_LT(r.err.size(), 300u) << "the refusal echoes the input";
  // An unknown key holding a newline (the scenario_json fuzz target's finding) is quoted as \x0A.
  const auto waypoints = scenario.find("\"waypoints_mm\"");
  write_file(dir / "newline_key.json", scenario.substr(0, waypoints) + "\"way\\npoints\": 1, " + scenario.substr(waypoints));
  expect_refusal("simulate " + quoted(dir / "newline_key.json") + " --out " + quoted(dir / "o3") + " -q", dir / "newline_key.json",
                 "unknown key(s) \"way\\x0Apoints\"");
}

// A .gwy whose root holds an object that holds an object ... 10^5 deep.
std::string nested_gwy(std::size_t depth) {
  const std::string type("GwyContainer\0", 13);
  const std::string component("a\0o", 3);  // name "a", type 'o' (object)
  std::vector<std::uint32_t> size(depth, 0);
  for (std::size_t k = depth - 1; k-- > 0;) size[k] = static_cast<std::uint32_t>(component.size() + type.size() + 4 + size[k + 1]);
  std::string out = "GWYP";
  for (std::size_t k = 0; k < depth; ++k) {
    out += type;
    out.append(reinterpret_cast<const char*>(&size[k]), 4);
    if (k + 1 < depth) out += component;
  }
  return out;
}

TEST(HostileInput, GwyddionAndNanoscope) {
  const fs::path dir = testing::scratch_dir();
  write_file(dir / "deep.gwy", nested_gwy(100000));
  expect_refusal("register " + quoted(dir / "deep.gwy") + " " + quoted(dir / "deep.gwy") + " --out " + quoted(dir / "o"),
                 dir / "deep.gwy", "nested deeper than 32");
  MRNAV_REQUIRE_SHARED(bruker, "afm/topostats_old_bruker.002");
  const std::string header = read_file(bruker);
  // valgrind saw 20,480 invalid reads before the buffer with a negative offset.
  for (const char* offset : {"-40960", "-1", "18446744073709551615", "1e300", "nan"}) {
    const fs::path f = dir / (std::string("offset") + offset + ".002");
    write_file(f, replace_once(header, "\\Data offset: 40960", std::string("\\Data offset: ") + offset));
    expect_refusal("register " + quoted(f) + " " + quoted(f) + " --out " + quoted(dir / "o"), f, "Data offset");
  }
  const fs::path wide = dir / "wide.002";
  // The Height image's own line length (the first "Samps/line" is the scan's).
  const auto height = header.find("\\Data offset: 40960");
  write_file(wide, header.substr(0, height) + replace_once(header.substr(height), "\\Samps/line: 256", "\\Samps/line: 4294967296"));
  expect_refusal("register " + quoted(wide) + " " + quoted(wide) + " --out " + quoted(dir / "o"), wide, "Samps/line");
}

// `dicom info --json` exited 1 on one string that was not UTF-8
// ("[json.exception.type_error.316] invalid UTF-8 byte at index 6: 0xFF").
// OpenCV's decoders wrote their own complaints on stderr ("imread_('...'): can't read header:
// OpenCV(4.6.0) ... RGBE read error", "[ERROR:0@0.006] ... OpenJPEG2000: JP2H box missing") before
// mrnav's refusal: found by the classify_image fuzz target.
TEST(HostileInput, ImagesTheDecodersCannotRead) {
  const fs::path dir = testing::scratch_dir();
  const std::string jp2_signature("\x00\x00\x00\x0cjP  \r\n\x87\n", 12);
  for (const auto& [name, bytes] : {std::pair<std::string, std::string>{"radiance.png", "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 8 +X 8\n\x02\x02"},
                                    {"jpeg2000.png", jp2_signature + std::string("\x00\x00\x00\x14", 4) + "ftypjp2 garbage"},
                                    {"cut.png", std::string("\x89PNG\r\n\x1a\n\x00\x00\x00\x0dIHDR\x00\x00", 18)}}) {
    write_file(dir / name, bytes);
    expect_refusal("classify --preset cnt-sem --pixel-size-m 1e-7 --out " + quoted(dir / "out") + " " + quoted(dir / name), dir / name,
                   "not a readable 2D image");
    EXPECT_FALSE(fs::exists(dir / "out"));
  }
}

TEST(HostileInput, DicomStringsThatAreNotUtf8) {
  const fs::path dir = testing::scratch_dir() / "series";
  mri::write_dicom_series(mri::make_phantom_volume(mri::centred_geometry({8, 8, 2}, {1e-3, 1e-3, 2e-3})), dir);
  for (const auto& e : fs::directory_iterator(dir)) {
    DcmFileFormat ff;
    ASSERT_TRUE(ff.loadFile(e.path().c_str()).good());
    ff.getDataset()->findAndDeleteElement(DCM_SpecificCharacterSet);
    ASSERT_TRUE(ff.getDataset()->putAndInsertString(DCM_SeriesDescription, "hostile \xFF\xFE name").good());
    ASSERT_TRUE(ff.saveFile(e.path().c_str()).good());
  }
  const auto r = run_command(mrnav_cmd("dicom info --json " + quoted(dir)));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json listing = nlohmann::json::parse(r.out);
  ASSERT_EQ(listing.size(), 1u);
  EXPECT_EQ(listing[0].value("description", std::string()), "hostile \u00ff\u00fe name") << listing[0].dump();
}

}  // namespace
}  // namespace mrnav
