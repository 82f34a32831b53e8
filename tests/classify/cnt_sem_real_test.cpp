// The cnt-sem preset and its built-in model on the real Zeiss SEM frames of
// ../shared/data/sem (no labels). Neither shows CNTs: the 512 px frame (50 kX,
// 11.65 nm/px) holds bright nanoparticles on a film with a crack, the 1024 px
// one (105x, 2.6 um/px) a polished polycrystal. Plausible output: it runs
// with the file's pixel size, the particles are found as objects, and
// nothing there is taken for a CNT.

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "classify/pipeline.hpp"
#include "classify/preset_cnt_sem.hpp"
#include "register/sem_tiff_reader.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::classify {
namespace {

Volume<float> as_volume(const reg::Scan& scan) {
  VolumeGeometry g;
  const int rows = reg::rows_above_in_frame_data_bar(scan.image.pixels);
  EXPECT_LT(rows, scan.image.pixels.rows);  // both files have a bar
  g.dims = {static_cast<std::size_t>(scan.image.pixels.cols), static_cast<std::size_t>(rows), 1};
  const double px = scan.image.geometry.pixel_width_m;
  g.spacing_m = Eigen::Vector3d(px, scan.image.geometry.pixel_height_m, px);
  Volume<float> v(g);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < scan.image.pixels.cols; ++x) v(std::size_t(x), std::size_t(y), 0) = scan.image.pixels.at<float>(y, x);
  return v;
}

struct Summary {
  std::size_t objects = 0, cnts = 0;
};

Summary classify_file(const std::filesystem::path& path, double expected_pixel_m, const Pipeline& p) {
  const reg::Scan scan = reg::read_sem_tiff(path);
  EXPECT_NEAR(scan.image.geometry.pixel_width_m, expected_pixel_m, 1e-3 * expected_pixel_m);
  const Volume<float> image = as_volume(scan);
  const SvmClassifier model =
      SvmClassifier::from_json(json::parse_text(default_cnt_sem_model_text(), "built-in cnt-sem model"), "built-in cnt-sem model");
  const PipelineResult r = p.run(image, &model);
  Summary s;
  s.objects = r.objects.size();
  double pce_sum = 0.0, pa_sum = 0.0;
  for (std::size_t c = 0; c < r.objects.size(); ++c) {
    const ObjectFeatures& f = r.objects[c];
    EXPECT_GE(f.pc_e, 0.0);
    EXPECT_LE(f.pc_e, 1.0);
    EXPECT_TRUE(std::isfinite(f.projected_size_m));
    EXPECT_GT(f.projected_size_m, 0.0);
    // Eq. 6.1/6.2 put the endpoints on the principal axis through the
    // centroid: on the object for a line, possibly outside the image for a
    // large irregular region. Checked for elongated objects.
    for (const Eigen::Vector3d& e : {f.endpoint_first_patient_m, f.endpoint_second_patient_m}) {
      const Eigen::Vector3d ijk = image.geometry().patient_to_index(e);
      EXPECT_TRUE(ijk.allFinite());
      if (f.pc_e < 0.9) continue;
      EXPECT_GE(ijk.x(), -0.5);
      EXPECT_LE(ijk.x(), double(image.dims()[0]) - 0.5);
      EXPECT_GE(ijk.y(), -0.5);
      EXPECT_LE(ijk.y(), double(image.dims()[1]) - 0.5);
    }
    s.cnts += p.class_name(r.predictions[c].label) == "cnt";
    pce_sum += f.pc_e;
    pa_sum += f.projected_size_m;
  }
  std::cout << path.filename().string() << ": " << image.dims()[0] << " x " << image.dims()[1] << " px at "
            << scan.image.geometry.pixel_width_m * 1e9 << " nm/px, threshold " << r.segmentation.threshold << ", " << s.objects
            << " objects, " << s.cnts << " cnt; mean PC_E " << (s.objects ? pce_sum / double(s.objects) : 0.0) << ", mean P_A "
            << (s.objects ? pa_sum / double(s.objects) * 1e9 : 0.0) << " nm\n";
  return s;
}

TEST(CntSemRealSem, ZeissNanoparticlesAreDebris) {
  MRNAV_REQUIRE_SHARED(path, "sem/rsciio_test_tiff_Zeiss_SEM_512pix.tif");
  // The preset drops objects under 0.2 um^2 (1470 px here): particles of
  // 50-150 nm are dust to it, so the frame is empty.
  const Summary preset = classify_file(path, 11.65e-9, pipeline_from_name_or_file("cnt-sem"));
  EXPECT_EQ(preset.objects, 0u);
  // Without the size floor the particles are segmented, and none is a CNT.
  json::Json graph = cnt_sem_pipeline_json();
  for (auto& n : graph["nodes"]) {
    if (n["op"] == "connected_components") n["params"]["min_volume_mm3"] = 0.0;
  }
  const Summary all = classify_file(path, 11.65e-9, Pipeline::from_json(graph, "cnt-sem without the size floor"));
  EXPECT_GE(all.objects, 10u);  // about thirty bright particles are visible
  EXPECT_EQ(all.cnts, 0u);
}

TEST(CntSemRealSem, ZeissPolycrystalOverviewRuns) {
  MRNAV_REQUIRE_SHARED(path, "sem/rsciio_test_tiff_Zeiss_SEM_1k.tif");
  const Summary s = classify_file(path, 2.614514e-6, pipeline_from_name_or_file("cnt-sem"));
  EXPECT_GT(s.objects, 0u);  // bright grain edges and inclusions
  EXPECT_EQ(s.cnts, 0u);
}

}  // namespace
}  // namespace mrnav::classify
