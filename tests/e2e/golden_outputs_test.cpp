// Golden outputs: a refactor changes no result. Each case runs the real binary as a user would
// and compares what it wrote with tests/golden/CASE/, byte for byte after removing what may
// differ between two runs of the same build: wall times, rates per second of wall time and the paths of the
// scratch folder. JSON is compared after a canonical dump (nlohmann writes the shortest text
// that reads back to the same double, so equal text is equal bits); CSV as written; a DICOM
// series as its geometry and voxel values (%.9g reads back to the same float).
//
// The results are those of this machine's thread count: the fast model and the Bloch engine sum
// per-thread partial grids, so another core count may move the last bits. After an intended
// change of result (said so in its commit), MRNAV_RECORD_GOLDEN=1 rewrites the files.

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "mri/dicom_series.hpp"
#include "tests/testing/sanitizers.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using testing::mrnav_cmd;
using testing::run_command;

const fs::path kGoldenDir = fs::path(MRNAV_SOURCE_DIR) / "tests" / "golden";

struct GoldenCase {
  std::string name;
  std::vector<std::string> commands;  // mrnav arguments; $OUT is the case's folder, $SRC and $SHARED as named
  std::vector<std::string> outputs;   // files or DICOM folders under $OUT; stdout.json is the last command's stdout
  std::string shared;                 // a shared data file the case needs ("" if none)
  bool slow_under_asan = false;
};

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); !from.empty() && at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
  return s;
}

bool is_timing_key(const std::string& key) {
  return key == "wall_s" || key == "timings" || key == "realtime_factor" || key == "spin_steps_per_s" || key == "outputs" ||
         (key.size() > 5 && key.ends_with("_wall"));
}

// Our own outputs, a few levels deep: the recursion's depth is the writer's, not a user's.
void drop_timings(nlohmann::json& j) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end();) {
      if (is_timing_key(it.key())) {
        it = j.erase(it);
      } else {
        drop_timings(*it);
        ++it;
      }
    }
  } else if (j.is_array()) {
    for (auto& e : j) drop_timings(e);
  }
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string dicom_values(const fs::path& folder) {
  const Volume<float> v = mri::read_single_volume(folder);
  const VolumeGeometry& g = v.geometry();
  std::string s;
  char line[128];
  std::snprintf(line, sizeof line, "dims %zu %zu %zu\n", g.dims[0], g.dims[1], g.dims[2]);
  s += line;
  for (int a = 0; a < 3; ++a) {
    std::snprintf(line, sizeof line, "spacing_m %.17g origin_m %.17g\n", g.spacing_m[a], g.origin_m[a]);
    s += line;
  }
  for (float x : v.voxels()) {
    std::snprintf(line, sizeof line, "%.9g\n", static_cast<double>(x));
    s += line;
  }
  return s;
}

// What of an output is compared, as text with the run's folders named $OUT/$SRC/$SHARED.
std::string canonical(const fs::path& path, const std::string& raw_text, const fs::path& out) {
  if (fs::is_directory(path)) return dicom_values(path);
  std::string text = raw_text;
  if (path.extension() == ".json") {
    nlohmann::json j = nlohmann::json::parse(text);
    drop_timings(j);
    text = j.dump(1) + "\n";
  }
  text = replace_all(text, out.string(), "$OUT");
  text = replace_all(text, testing::shared_data_dir().string(), "$SHARED");
  return replace_all(text, MRNAV_SOURCE_DIR, "$SRC");
}

std::string expand(std::string args, const fs::path& out) {
  args = replace_all(args, "$OUT", testing::quoted(out));
  args = replace_all(args, "$SHARED", testing::quoted(testing::shared_data_dir()));
  return replace_all(args, "$SRC", testing::quoted(MRNAV_SOURCE_DIR));
}

std::vector<GoldenCase> cases() {
  std::vector<GoldenCase> c;
  for (const char* s : {"parcours", "channel-flow", "bifurcation", "rise-3d", "two-capsules"})
    c.push_back({std::string("simulate-") + s,
                 {std::string("simulate $SRC/examples/scenarios/") + s + ".json --out $OUT/run -q"},
                 {"run/run.json", "run/trajectory.csv"},
                 "",
                 true});
  for (const char* seq : {"gre", "se", "ssfse", "bssfp"})
    for (const char* engine : {"fast", "exact"})
      c.push_back({std::string("scan-") + seq + "-" + engine,
                   {std::string("scan --example ferrofluid --sequence ") + seq + " --engine " + engine + " --matrix 32x32 --out $OUT/scan"},
                   {"scan/scan.json", "scan/dicom"},
                   "",
                   std::string(engine) == "exact"});
  c.push_back({"scan-pulseq-gre",
               {"scan --example agarose-spheres --sequence $SRC/tests/golden/inputs/gre16.seq --out $OUT/scan"},
               {"scan/scan.json", "scan/dicom"},
               "",
               true});
  c.push_back({"localize-ferrofluid-3d",
               {"scan --example ferrofluid --sequence gre --matrix 32x32x16 --fov-mm 96 --slice-mm 3 --out $OUT/scan",
                "localize $OUT/scan/dicom --json"},
               {"scan/dicom", "stdout.json"},
               ""});
  c.push_back({"classify-capsule-mri",
               {"scan --example ferrofluid --sequence gre --matrix 32x32x16 --fov-mm 96 --slice-mm 3 --out $OUT/scan",
                "classify --preset capsule-mri $OUT/scan/dicom --json"},
               {"stdout.json"},
               ""});
  for (const char* k : {"2", "3"})
    c.push_back({std::string("register-graf-1-") + k,
                 {std::string("register $SHARED/oxford/graf/img") + k + ".ppm $SHARED/oxford/graf/img1.ppm --model homography --out $OUT/reg"},
                 {"reg/transform.json"},
                 std::string("oxford/graf/img") + k + ".ppm",
                 true});
  c.push_back({"register-graf-1-2-sra",
               {"register $SHARED/oxford/graf/img2.ppm $SHARED/oxford/graf/img1.ppm --out $OUT/reg"},
               {"reg/transform.json"},
               "oxford/graf/img2.ppm",
               true});
  for (const char* im : {"rsciio_test_tiff_Zeiss_SEM_1k", "rsciio_test_tiff_Zeiss_SEM_512pix"})
    c.push_back({std::string("classify-cnt-sem-") + im,
                 {std::string("classify --preset cnt-sem $SHARED/sem/") + im + ".tif --out $OUT/cls"},
                 {"cls/objects.json", "cls/objects.csv"},
                 std::string("sem/") + im + ".tif"});
  c.push_back({"train-cnt-sem-synthetic",
               {"train --preset cnt-sem --synthetic 6 --seed 5 --write-synthetic $OUT/sem --out $OUT/model.json",
                "classify --preset cnt-sem $OUT/sem/sem_0001.png --pixel-size-m 1.2733437425269354e-07 --model $OUT/model.json --json"},
               {"model.json", "stdout.json"},
               "",
               true});
  return c;
}

void PrintTo(const GoldenCase& g, std::ostream* os) { *os << g.name; }

class GoldenOutputs : public ::testing::TestWithParam<GoldenCase> {};

TEST_P(GoldenOutputs, MatchTheRecordedResults) {
  const GoldenCase& g = GetParam();
  if (!g.shared.empty() && testing::shared_data(g.shared).empty())
    GTEST_SKIP() << "shared data " << g.shared << " absent under " << testing::shared_data_dir();
  if (g.slow_under_asan) MRNAV_SKIP_UNDER_ASAN("a full run of the binary; the Release suite compares it");
  const fs::path out = testing::scratch_dir();
  testing::CommandResult r;
  for (const std::string& args : g.commands) {
    r = run_command(mrnav_cmd(expand(args, out)));
    ASSERT_EQ(r.exit_code, 0) << args << "\n" << r.err;
  }
  {
    std::ofstream(out / "stdout.json") << r.out;
  }
  const bool record = std::getenv("MRNAV_RECORD_GOLDEN") != nullptr;
  for (const std::string& name : g.outputs) {
    const fs::path produced = out / name;
    ASSERT_TRUE(fs::exists(produced)) << name;
    const std::string got = canonical(produced, fs::is_directory(produced) ? "" : slurp(produced), out);
    const fs::path golden = kGoldenDir / g.name / (fs::path(name).filename().string() + (fs::is_directory(produced) ? ".values" : ""));
    if (record) {
      fs::create_directories(golden.parent_path());
      std::ofstream(golden, std::ios::binary) << got;
      continue;
    }
    ASSERT_TRUE(fs::exists(golden)) << golden << " missing: record with MRNAV_RECORD_GOLDEN=1";
    const std::string want = slurp(golden);
    if (got == want) continue;
    // The first differing line says where; the whole file is in the scratch folder.
    std::istringstream a(got), b(want);
    std::string la, lb;
    int line = 1;
    while (std::getline(a, la) && std::getline(b, lb) && la == lb) ++line;
    ADD_FAILURE() << g.name << "/" << name << " differs from " << golden << " at line " << line << ":\n  got:  " << la
                  << "\n  want: " << lb << "\n(output kept in " << out << ")";
  }
}

std::string case_name(const ::testing::TestParamInfo<GoldenCase>& param) {
  std::string n = param.param.name;
  for (char& ch : n)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(Cases, GoldenOutputs, ::testing::ValuesIn(cases()), case_name);

}  // namespace
}  // namespace mrnav
