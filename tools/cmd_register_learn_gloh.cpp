// mrnav register-learn-gloh: learns GLOH's PCA basis (272 -> 128) on a stated
// set of synthetic scenes and writes it as register/data/gloh_pca.inc.
#include <iostream>
#include <string>

#include "core/log.hpp"
#include "register/detectors.hpp"
#include "register/gloh_pca.hpp"
#include "register/synthetic.hpp"
#include "tools/commands.hpp"

namespace mrnav::tools {
namespace {

struct LearnGlohOptions {
  std::string out;
  int scenes = 20;
};

int run_learn_gloh(const LearnGlohOptions& o) {
  // The set: rounded-rectangle scenes of thesis 7.2.3 (seeds 101.., 512 px, 8..17 objects
  // per side), each as rendered and with the modality effects of fig. 7.11 applied, so that
  // the basis spans AFM- and SEM-like appearance; regions of SIFT and MSER (both built in always).
  std::vector<cv::Mat> images;
  for (int i = 0; i < o.scenes; ++i) {
    reg::SceneOptions so;
    so.width_px = so.height_px = 512;
    so.objects_per_side = 8 + i % 10;
    so.seed = 101 + static_cast<unsigned>(i);
    const cv::Mat scene = reg::render_scene(so);
    reg::ModalityEffects e;
    e.dilation_x_px = e.dilation_y_px = 2;
    e.ramp_intensity = 0.5;
    e.noise_sigma = 0.05;
    e.noise_seed = 200 + static_cast<unsigned>(i);
    const reg::SyntheticPair pair = reg::make_synthetic_pair(scene, Eigen::Matrix3d::Identity(), 512, 512, e);
    for (const cv::Mat& f : {pair.base, pair.target}) {
      cv::Mat u8;
      f.convertTo(u8, CV_8U, 255.0);
      images.push_back(u8);
    }
  }
  const std::string provenance = std::to_string(o.scenes) + " synthetic scenes (thesis 7.2.3, seeds 101-" + std::to_string(100 + o.scenes) +
                                 ", 512 px), each plain and with dilation 2 px, ramp 0.5, noise 0.05; sift + mser regions";
  const reg::GlohPca pca = reg::learn_gloh_pca(images, {"sift", "mser"}, provenance);
  reg::write_gloh_pca_inc(pca, o.out);
  std::cout << "wrote " << o.out << ": " << pca.provenance << "\n";
  return 0;
}

}  // namespace

void add_register_learn_gloh_command(CLI::App& app) {
  auto o = std::make_shared<LearnGlohOptions>();
  CLI::App* cmd = app.add_subcommand("register-learn-gloh",
                                     "learn the GLOH descriptor's PCA basis (272 -> 128) on synthetic scenes and write it as "
                                     "the C++ data file register/data/gloh_pca.inc (rebuild to use it)");
  cmd->add_option("--out", o->out, "output file (register/data/gloh_pca.inc)")->required();
  cmd->add_option("--scenes", o->scenes, "number of synthetic scenes")->default_val(20)->check(CLI::Range(2, 1000));
  cmd->callback([o] {
    if (const int rc = run_learn_gloh(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
