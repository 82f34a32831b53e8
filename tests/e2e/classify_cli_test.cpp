// mrnav classify and mrnav train --preset/--pipeline on labelled 2D image
// folders as a user runs them: a pipeline JSON that tells lines from blobs is
// trained on generated images, then classifies held-out ones (classes,
// endpoints, lengths, overlays); capsule-mri on a synthetic DICOM series;
// bad input exits 2 and writes nothing.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <random>
#include <set>

#include "classify/labelled_image.hpp"
#include "classify/pipeline.hpp"
#include "classify/synthetic_capsule_scene.hpp"
#include "mri/dicom_writer.hpp"
#include "tests/testing/sanitizers.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav {
namespace {
namespace fs = std::filesystem;
using testing::mrnav_cmd;
using testing::quoted;
using testing::run_command;

constexpr double kPixel_m = 0.5e-6;

// Dark substrate with bright lines (20-60 px long, 3 px wide, any angle) and discs (radius 4-7 px).
classify::LabelledImage lines_and_blobs(unsigned seed, const std::string& name) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  classify::LabelledImage im;
  im.name = name;
  im.pixel_size_m = kPixel_m;
  VolumeGeometry g;
  g.dims = {160, 120, 1};
  g.spacing_m = Eigen::Vector3d::Constant(kPixel_m);
  im.grey = Volume<float>(g, 0.1f);
  std::normal_distribution<double> noise(0.0, 0.02);
  for (auto& v : im.grey.voxels()) v = static_cast<float>(v + noise(rng));
  for (int k = 0; k < 6; ++k) {
    const double cx = 20 + (k % 3) * 50 + 10 * u(rng), cy = 30 + (k / 3) * 60 + 5 * u(rng);
    const bool line = k % 2 == 0;
    const double angle = 3.14159265 * u(rng), half = 10 + 10 * u(rng), radius = 4 + 3 * u(rng);
    const double dx = std::cos(angle), dy = std::sin(angle);
    int x0 = 1000, y0 = 1000, x1 = -1, y1 = -1;
    for (std::size_t y = 0; y < g.dims[1]; ++y)
      for (std::size_t x = 0; x < g.dims[0]; ++x) {
        const double px = static_cast<double>(x) - cx, py = static_cast<double>(y) - cy;
        const double along = px * dx + py * dy, across = -px * dy + py * dx;
        const bool in = line ? std::abs(along) <= half && std::abs(across) <= 1.5 : px * px + py * py <= radius * radius;
        if (!in) continue;
        im.grey(x, y, 0) = 0.9f;
        x0 = std::min(x0, int(x)), y0 = std::min(y0, int(y)), x1 = std::max(x1, int(x)), y1 = std::max(y1, int(y));
      }
    classify::LabelledObject o{line ? "line" : "blob", {cx, cy}, {x0, y0, x1, y1}, nullptr};
    if (line) o.extra = {{"length_m", 2 * half * kPixel_m}};
    im.objects.push_back(o);
  }
  return im;
}

const char* kPipeline = R"({"pipeline": "lines", "version": 1, "nodes": [
  {"name": "in", "op": "input"},
  {"name": "seg", "op": "threshold", "inputs": {"image": "in"}, "params": {"method": "otsu"}},
  {"name": "objects", "op": "connected_components", "inputs": {"mask": "seg"}, "params": {"connectivity": 8, "min_voxels": 5}},
  {"name": "features", "op": "features", "inputs": {"objects": "objects", "image": "in"}, "params": {"features": ["pc_e", "roundness"]}},
  {"name": "svm", "op": "svm", "inputs": {"features": "features"}, "params": {"classes": {"line": 1, "blob": 0}}}]})";

TEST(ClassifyCli, TrainsOnALabelledFolderThenClassifiesHeldOutImages) {
  const auto dir = testing::scratch_dir();
  std::ofstream(dir / "lines.json") << kPipeline;
  for (unsigned s = 1; s <= 4; ++s) write_labelled_image(lines_and_blobs(s, "train" + std::to_string(s)), dir / "train");
  const auto train = run_command(mrnav_cmd("train --pipeline " + quoted(dir / "lines.json") + " --data " + quoted(dir / "train") +
                                           " --folds 3 --out " + quoted(dir / "model.json")));
  ASSERT_EQ(train.exit_code, 0) << train.err;
  EXPECT_NE(train.out.find("24 of 24 labelled objects segmented"), std::string::npos) << train.out;

  const classify::LabelledImage test = lines_and_blobs(99, "test");
  write_labelled_image(test, dir / "test");
  const fs::path png = dir / "test" / "test.png";
  const auto r = run_command(mrnav_cmd("classify --pipeline " + quoted(dir / "lines.json") + " " + quoted(png) + " --model " +
                                       quoted(dir / "model.json") + " --pixel-size-m 0.5e-6 --json --out " + quoted(dir / "out")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.size(), test.objects.size()) << j.dump(1);
  for (const auto& o : j) {
    for (const char* key : {"class", "score", "centroid_px", "bbox_px", "pc_e", "roundness"}) ASSERT_TRUE(o.contains(key)) << key;
    // The nearest labelled object is the one this is.
    const classify::LabelledObject* truth = nullptr;
    double best = 1e9;
    for (const auto& t : test.objects) {
      const double d = std::hypot(o["centroid_px"][0].get<double>() - t.centroid_px[0], o["centroid_px"][1].get<double>() - t.centroid_px[1]);
      if (d < best) best = d, truth = &t;
    }
    ASSERT_LT(best, 2.0) << o.dump();
    EXPECT_EQ(o["class"], truth->class_name) << o.dump();
    if (truth->class_name == "line") {
      ASSERT_TRUE(o.contains("endpoints_px")) << o.dump();
      // Endpoints of the pixel set, the drawn length within the 3 px width's corners.
      EXPECT_NEAR(o["length_m"].get<double>(), truth->extra["length_m"].get<double>(), 3 * kPixel_m) << o.dump();
      EXPECT_GE(o["orientation_deg"].get<double>(), 0.0);
      EXPECT_LT(o["orientation_deg"].get<double>(), 180.0);
    }
  }
  EXPECT_TRUE(fs::exists(dir / "out" / "test.overlay.png"));
  EXPECT_TRUE(fs::exists(dir / "out" / "objects.json"));
  {  // objects.csv: the same objects, a header, one row each, the class column quoted.
    std::ifstream csv(dir / "out" / "objects.csv");
    std::string header, line;
    ASSERT_TRUE(std::getline(csv, header));
    EXPECT_NE(header.find("centroid_px_0,centroid_px_1,class"), std::string::npos) << header;
    std::size_t rows = 0, lines = 0;
    while (std::getline(csv, line)) rows += !line.empty(), lines += line.find("\"line\"") != std::string::npos;
    EXPECT_EQ(rows, j.size());
    EXPECT_GT(lines, 0u);
  }
  // The table names the classes.
  const auto table = run_command(mrnav_cmd("classify --pipeline " + quoted(dir / "lines.json") + " " + quoted(png) + " --model " +
                                           quoted(dir / "model.json")));
  EXPECT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("line"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("blob"), std::string::npos) << table.out;
}

TEST(ClassifyCli, CapsulePresetOnADicomSeries) {
  const auto dir = testing::scratch_dir();
  std::mt19937 rng(4321);
  const auto scene = classify::random_scene(classify::default_scene_geometry(), 1, 3, rng);
  mri::write_dicom_series(classify::render_scene(scene, 3), dir / "series");
  const auto r = run_command(mrnav_cmd("classify --preset capsule-mri " + quoted(dir / "series") + " --json --out " + quoted(dir / "out")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  int capsules = 0;
  for (const auto& o : j) {
    capsules += o["class"] == "capsule";
    EXPECT_EQ(o["centroid_px"].size(), 3u);
    EXPECT_EQ(o["bbox_px"].size(), 6u);
  }
  EXPECT_EQ(capsules, 1) << j.dump(1);
  EXPECT_TRUE(fs::exists(dir / "out" / "series.overlay.png"));
}

// The cnt-sem preset end to end: the generator writes a labelled folder while training the model
// as the built-in one was made, `--data` trains on that folder, and classify finds the isolated
// tubes of the generated frames with the built-in model (endpoints and length from --pixel-size-m).
TEST(ClassifyCli, CntSemGeneratedFolderTrainsAndClassifies) {
  MRNAV_SKIP_UNDER_ASAN("two trainings on generated 1024x768 SEM frames; the cnt-sem unit tests cover the code");
  const auto dir = testing::scratch_dir();
  const auto gen = run_command(mrnav_cmd("train --preset cnt-sem --synthetic 6 --seed 5 --write-synthetic " + quoted(dir / "sem") +
                                         " --out " + quoted(dir / "m1.json")));
  ASSERT_EQ(gen.exit_code, 0) << gen.err;
  ASSERT_TRUE(fs::exists(dir / "sem" / "sem_0001.png"));
  const auto data = run_command(mrnav_cmd("train --preset cnt-sem --data " + quoted(dir / "sem") +
                                          " --unlabelled-class debris --folds 3 --out " + quoted(dir / "m2.json")));
  ASSERT_EQ(data.exit_code, 0) << data.err;
  const auto images = classify::read_labelled_images(dir / "sem");
  int tubes = 0, found = 0, false_cnt = 0;
  for (const auto& im : images) {
    if (im.objects.empty()) continue;
    char pixel[32];
    std::snprintf(pixel, sizeof pixel, "%.6g", im.pixel_size_m);
    const auto r = run_command(mrnav_cmd("classify --preset cnt-sem " + quoted(dir / "sem" / (im.name + ".png")) + " --pixel-size-m " +
                                         pixel + " --json"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    auto inside = [](const nlohmann::json& o, const classify::LabelledObject& t) {
      const double x = o["centroid_px"][0].get<double>(), y = o["centroid_px"][1].get<double>();
      return x >= t.bbox_px[0] && x <= t.bbox_px[2] && y >= t.bbox_px[1] && y <= t.bbox_px[3];
    };
    for (const auto& t : im.objects) {
      if (t.class_name != "cnt" || !t.extra.value("isolated", false) || t.extra.value("crossing", false)) continue;
      ++tubes;
      for (const auto& o : j)
        if (o["class"] == "cnt" && inside(o, t)) {
          ++found;
          // The tips by projection on the axis: within 15 % of the tube's length (the blur at rising tips).
          EXPECT_NEAR(o["length_m"].get<double>(), t.extra["length_m"].get<double>(), 0.15 * t.extra["length_m"].get<double>());
          break;
        }
    }
    for (const auto& o : j) {
      if (o["class"] != "cnt") continue;
      bool any = false;
      for (const auto& t : im.objects) any = any || (t.class_name == "cnt" && inside(o, t));
      false_cnt += !any;
    }
  }
  std::printf("cnt-sem on %zu generated frames: %d of %d isolated tubes found, %d cnt outside every tube\n", images.size(), found, tubes,
              false_cnt);
  ASSERT_GT(tubes, 3);
  // The held-out recall is 93 % (docs/classify.md): allow one miss in this handful.
  EXPECT_GE(found, tubes - 1);
  EXPECT_EQ(false_cnt, 0);
}

// The oocyte-om stream end to end: a model from one synthetic stream, a second stream written as a
// frame folder (with calibration.png and per-frame labels), classified with one decision per
// tracked object that agrees with the labelled object it was decided on (issue: >= 98 %); the
// built-in model decides them alike.
TEST(ClassifyCli, OocyteStreamOneDecisionPerObject) {
  MRNAV_SKIP_UNDER_ASAN("two synthetic streams of 640x480 frames and a tracked run; the oocyte-om unit tests cover the code");
  const auto dir = testing::scratch_dir();
  const auto train = run_command(mrnav_cmd("train --preset oocyte-om --synthetic 240 --seed 11 --out " + quoted(dir / "m.json")));
  ASSERT_EQ(train.exit_code, 0) << train.err;
  const auto gen = run_command(mrnav_cmd("train --preset oocyte-om --synthetic 120 --seed 12 --write-synthetic " + quoted(dir / "stream") +
                                         " --out " + quoted(dir / "m12.json")));
  ASSERT_EQ(gen.exit_code, 0) << gen.err;
  ASSERT_TRUE(fs::exists(dir / "stream" / "calibration.png"));
  // --data trains on the folder as --synthetic did on the stream.
  const auto data = run_command(mrnav_cmd("train --preset oocyte-om --data " + quoted(dir / "stream") + " --out " + quoted(dir / "m2.json")));
  ASSERT_EQ(data.exit_code, 0) << data.err;
  const auto r = run_command(mrnav_cmd("classify --preset oocyte-om " + quoted(dir / "stream") + " --model " + quoted(dir / "m.json") +
                                       " --json --out " + quoted(dir / "out")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto decisions = nlohmann::json::parse(r.out);
  const auto frames = classify::read_labelled_images(dir / "stream");
  ASSERT_EQ(frames.size(), 120u);
  std::set<int> tracks;
  int agree = 0;
  for (const auto& d : decisions) {
    for (const char* key : {"class", "score", "centroid_px", "bbox_px", "roundness", "size_half_roi", "poles", "track"})
      ASSERT_TRUE(d.contains(key)) << key;
    EXPECT_TRUE(tracks.insert(d["track"].get<int>()).second) << "two decisions for track " << d["track"];
    const auto& f = frames.at(d["frame"].get<std::size_t>());
    const classify::LabelledObject* truth = nullptr;
    double best = 40.0;  // px: a cut-off view's centroid lags its object's
    for (const auto& t : f.objects) {
      const double dist = std::hypot(t.centroid_px[0] - d["centroid_px"][0].get<double>(), t.centroid_px[1] - d["centroid_px"][1].get<double>());
      if (dist < best) best = dist, truth = &t;
    }
    ASSERT_NE(truth, nullptr) << d.dump();
    agree += truth->class_name == d["class"];
  }
  ASSERT_GT(decisions.size(), 10u);
  EXPECT_GE(agree, 0.98 * static_cast<double>(decisions.size())) << agree << " of " << decisions.size();
  EXPECT_TRUE(fs::exists(dir / "out" / "objects.json"));
  EXPECT_FALSE(fs::exists(dir / "out" / "frames")) << "PNG frames only with --frame-pngs";
  // The annotated video: every frame, at the folder's 60 frames/s, with the decided objects' boxes
  // in colour (green viable, red defect) on the grey frame.
  cv::VideoCapture video((dir / "out" / "annotated.avi").string());
  ASSERT_TRUE(video.isOpened());
  EXPECT_DOUBLE_EQ(video.get(cv::CAP_PROP_FPS), 60.0);
  std::vector<cv::Mat> shown;
  for (cv::Mat m; video.read(m);) shown.push_back(m.clone());
  ASSERT_EQ(shown.size(), 120u);
  EXPECT_EQ(shown[0].cols, 640);
  EXPECT_EQ(shown[0].rows, 480);
  for (const auto& d : decisions) {
    const cv::Mat& m = shown.at(d["frame"].get<std::size_t>());
    const int y0 = d["bbox_px"][1].get<int>(), x0 = d["bbox_px"][0].get<int>(), x1 = d["bbox_px"][2].get<int>();
    int coloured = 0;  // on the box's top edge; a grey frame has G = R everywhere, Motion-JPEG blurs colour by some tens
    for (int x = x0; x <= x1; ++x) {
      const cv::Vec3b px = m.at<cv::Vec3b>(y0, x);
      coloured += std::abs(static_cast<int>(px[1]) - static_cast<int>(px[2])) > 60;
    }
    EXPECT_GT(coloured, (x1 - x0) / 2) << "track " << d["track"] << " in frame " << d["frame"];
  }
  // The built-in model (seed 11, 360 frames) decides every object of this stream as well; --frame-pngs
  // writes the annotated frames as PNGs too.
  const auto builtin = run_command(mrnav_cmd("classify --preset oocyte-om " + quoted(dir / "stream") + " --json --frame-pngs --out " +
                                             quoted(dir / "out-builtin")));
  ASSERT_EQ(builtin.exit_code, 0) << builtin.err;
  const auto builtin_decisions = nlohmann::json::parse(builtin.out);
  ASSERT_EQ(builtin_decisions.size(), decisions.size());
  int same = 0;
  for (std::size_t i = 0; i < decisions.size(); ++i) same += builtin_decisions[i]["class"] == decisions[i]["class"];
  EXPECT_GE(same, 0.98 * static_cast<double>(decisions.size()));
  EXPECT_TRUE(fs::exists(dir / "out-builtin" / "frames" / "0119.png"));
  EXPECT_TRUE(fs::exists(dir / "out-builtin" / "annotated.avi"));
  // --frame-pngs without --out, or for still images: exit 2.
  EXPECT_EQ(run_command(mrnav_cmd("classify --preset oocyte-om " + quoted(dir / "stream") + " --frame-pngs")).exit_code, 2);
  // No calibration: exit 2, nothing written.
  fs::remove(dir / "stream" / "calibration.png");
  const auto no_cal = run_command(mrnav_cmd("classify --preset oocyte-om " + quoted(dir / "stream") + " --model " + quoted(dir / "m.json") +
                                            " --out " + quoted(dir / "o2")));
  EXPECT_EQ(no_cal.exit_code, 2);
  EXPECT_NE(no_cal.err.find("calibration"), std::string::npos) << no_cal.err;
  EXPECT_FALSE(fs::exists(dir / "o2"));
  // A still image is no video: the refusal says what to pass, not "a video needs" (issue 22).
  fs::path still;
  for (const auto& e : fs::directory_iterator(dir / "stream"))
    if (e.path().extension() == ".png") still = e.path();
  ASSERT_FALSE(still.empty());
  const auto still_no_cal = run_command(mrnav_cmd("classify --preset oocyte-om " + quoted(still) + " --out " + quoted(dir / "o3")));
  EXPECT_EQ(still_no_cal.exit_code, 2);
  EXPECT_NE(still_no_cal.err.find("pass --calibration IMAGE"), std::string::npos) << still_no_cal.err;
  EXPECT_EQ(still_no_cal.err.find("video"), std::string::npos) << still_no_cal.err;
  EXPECT_FALSE(fs::exists(dir / "o3"));
}

TEST(ClassifyCli, BadInputExitsTwoNamingItAndWritesNothing) {
  const auto dir = testing::scratch_dir();
  std::ofstream(dir / "lines.json") << kPipeline;
  write_labelled_image(lines_and_blobs(1, "a"), dir / "images");
  const std::string png = quoted(dir / "images" / "a.png");
  std::ofstream(dir / "broken.png") << "not an image";
  const std::string out = " --out " + quoted(dir / "out");
  struct Case {
    std::string args, names;
  };
  const std::vector<Case> cases{
      {"classify " + png + out, "--preset"},
      {"classify --preset capsule-mri --pipeline " + quoted(dir / "lines.json") + " " + png + out, "--preset"},
      {"classify --preset no-such " + png + out, "no-such"},
      // A PNG has no pixel size: cnt-sem classed every object debris without a word.
      {"classify --preset cnt-sem " + png + out, "--pixel-size-m"},
      {"classify --pipeline " + quoted(dir / "lines.json") + " " + png + " " + quoted(dir / "broken.png") + out, "broken.png"},
      {"classify --pipeline " + quoted(dir / "lines.json") + " " + quoted(dir / "absent.png") + out, "absent.png"},
      // The capsule model was trained for another pipeline.
      {"classify --pipeline " + quoted(dir / "lines.json") + " " + png + " --model " + quoted(dir / "capsule.json") + out, "capsule-mri"},
      {"train --preset no-such --data " + quoted(dir / "images") + " --out " + quoted(dir / "m.json"), "no-such"},
      {"train --pipeline " + quoted(dir / "lines.json") + " --data " + quoted(dir / "empty") + " --out " + quoted(dir / "m.json"), "empty"},
  };
  // A capsule-mri model file to misuse.
  const auto capsule = run_command(mrnav_cmd("train --synthetic 6 --folds 2 --out " + quoted(dir / "capsule.json")));
  ASSERT_EQ(capsule.exit_code, 0) << capsule.err;
  fs::create_directories(dir / "empty");
  for (const Case& c : cases) {
    const auto r = run_command(mrnav_cmd(c.args));
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.names), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_FALSE(fs::exists(dir / "out")) << c.args;
    EXPECT_FALSE(fs::exists(dir / "m.json")) << c.args;
  }
}

// The op table a user writing a pipeline JSON (or the composer) reads: every op, its ports and its
// parameters; a pipeline using a parameter outside the printed range is refused naming it.
TEST(ClassifyCli, PrintsTheNodeKindsAndRefusesAParameterOutsideTheirRange) {
  const auto r = run_command(mrnav_cmd("classify --print-node-kinds"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json schema = nlohmann::json::parse(r.out);
  std::vector<std::string> names;
  for (const auto& op : schema["ops"]) names.push_back(op["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"input", "gaussian", "median", "threshold", "em_segment", "fill_holes",
                                             "connected_components", "features", "svm", "rgb_input", "hsv", "hsv_channel",
                                             "ground_plane", "running_background", "canny", "calibrated_threshold"}));
  const fs::path dir = testing::scratch_dir();
  nlohmann::json graph = classify::preset_pipeline_json("capsule-mri");
  graph["nodes"][1]["params"]["separation_sigmas"] = -1.0;
  std::ofstream(dir / "bad.json") << graph.dump();
  const auto bad = run_command(mrnav_cmd("classify --pipeline " + quoted(dir / "bad.json") + " " + quoted(dir / "none.nrrd")));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("node \"segment\".params.separation_sigmas: must be >= 0"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace mrnav
