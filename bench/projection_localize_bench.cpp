// Off-resonance-selective projections of the parcours capsule (issue 20's projection tracking): the
// default parcours world (examples/scenarios/parcours.json: the floating ferrofluid capsule at the water
// surface, the acrylic box and obstacle, the phantom's susceptibility field at 4 mm, 3 T), projections
// along x and z (in the navigation plane, across and along B0) over 320 mm, the capsule at random
// places in the fluid, receiver noise at SNR 20 and 40 of the projection's peak. Prints the mean and
// largest error of the fits (sim/projection_fit.hpp): the uniform-medium prediction with the phantom's
// field map at the capsule taken off, fitted to the magnitude or coherently, and the prediction in the
// phantom itself (PhantomProjectionModel, what the loop uses, the projection centred on a prediction
// within ~1 mm as the loop's), the fit's wall time per projection beside the target (< 5 ms) and the
// simulator's time to image one projection, for 64 samples of 5 mm at 260 Hz/px (the frame's), 256 of
// 1.25 mm at 1000 Hz/px, the same without the phantom's own field, and 128 of 2.5 mm at 250 Hz/px
// (the loop's default).
//
// usage: projection_localize_bench [POSITIONS=40]

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bench/machine_line.hpp"
#include "core/constants.hpp"
#include "core/json.hpp"
#include "core/wall_clock.hpp"
#include "sim/field_model.hpp"
#include "sim/projection_fit.hpp"
#include "sim/selective_projection.hpp"
#include "sim/world.hpp"
#include "sim/world_scene.hpp"

namespace mrnav::sim {
namespace {

World parcours_world() {
  std::ifstream in(std::string(MRNAV_SOURCE_DIR) + "/examples/scenarios/parcours.json");
  std::stringstream text;
  text << in.rdbuf();
  return read_world(json::Json::parse(text.str()).at("world"), "parcours.json: world");
}

struct Config {
  const char* name;
  std::size_t samples;
  double bandwidth_Hz_per_px;
  bool body_field;
  bool coherent = false;  // ProjectionTemplate::fit_coherent, else the magnitude fit
  bool in_phantom = false;  // PhantomProjectionModel (coherent, the phantom's field and surface in the prediction)
};

void run_config(const World& world, const Config& config, int positions) {
  Scene scene = world_scene(world, 3.0, 4.0);
  scene.susceptibility_field = config.body_field;
  const FieldModel field_map(without_objects(scene));  // the world model's field map, as the loop has it
  const Eigen::Vector3d start = scene.objects.at(0).magnetic_shape().center_m;
  const Material water = scene.material_at(start + Eigen::Vector3d(0.0, 0.01, 0.0));  // below the floating capsule
  std::mt19937_64 rng(11);
  // In the parcours' free water: |x|, |z| in [40, 130] mm, away from the central obstacle, at the surface.
  std::uniform_real_distribution<double> along(40e-3, 130e-3), sign(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int a : {0, 2}) {
    ProjectionAcquisition acq;
    acq.axis = a == 0 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
    acq.samples = config.samples;
    acq.fov_m = 0.32;
    acq.bandwidth_Hz_per_px = config.bandwidth_Hz_per_px;
    SelectiveProjector projector(scene, acq);
    const ProjectionTemplate model(scene.objects[0], water, scene.b0_T, acq);
    PhantomProjectionModel phantom_model(scene, 0, acq);
    for (double snr : {40.0, 20.0}) {
      double sum = 0.0, worst = 0.0, fit_s = 0.0, image_s = 0.0;
      for (int i = 0; i < positions; ++i) {
        Eigen::Vector3d at = start;
        at.x() = std::copysign(along(rng), sign(rng));
        at.z() = std::copysign(along(rng), sign(rng));
        projector.set_object_center(0, at);
        // The loop's prediction: within a millimetre or two of the truth; the loop centres its projection there.
        const Eigen::Vector3d predicted = at + Eigen::Vector3d(gauss(rng), 0.0, gauss(rng)) * 1e-3;
        if (config.in_phantom) projector.aim(acq.axis, predicted);
        auto t0 = WallClock::now();
        std::vector<std::complex<double>> p = projector.project();
        image_s += seconds_since(t0);
        double peak = 0.0;
        for (const auto& v : p) peak = std::max(peak, std::abs(v));
        for (auto& v : p) v += std::complex<double>(gauss(rng), gauss(rng)) * (peak / snr);
        t0 = WallClock::now();
        // The field map at the capsule's place (the loop would take it at its track, within ~1 mm).
        const double background_Hz = kGammaBarProton_Hz_per_T * field_map.background_dbz_T(at);
        ProjectionFix fix;
        if (config.in_phantom) {
          fix = phantom_model.fit(p, acq.axis, predicted, 15e-3);
          fix.offset_m += (predicted - acq.center_m).dot(acq.axis);  // from the acquisition's centre, as the others
        } else {
          fix = config.coherent ? model.fit_coherent(p, background_Hz) : model.fit(p, background_Hz);
        }
        fit_s += seconds_since(t0);
        const double err = std::abs(fix.offset_m - (at - acq.center_m).dot(acq.axis));
        sum += err;
        worst = std::max(worst, err);
      }
      std::printf("%-34s %-4s %-5.0f %8.3f %8.3f %8.3f %9.3f %7zu\n", config.name, a == 0 ? "x" : "z", snr, sum / positions * 1e3,
                  worst * 1e3, fit_s / positions * 1e3, image_s / positions * 1e3, projector.spin_count());
    }
  }
}

int run(int positions) {
  const World world = parcours_world();
  std::printf("%-34s %-4s %-5s %8s %8s %8s %9s %7s\n", "projection", "axis", "SNR", "mean mm", "max mm", "fit ms", "image ms",
              "spins");
  const Config configs[] = {{"64 x 5 mm, 260 Hz/px", 64, 260.0, true},
                            {"256 x 1.25 mm, 1000 Hz/px", 256, 1000.0, true},
                            {"256, 1000 Hz/px, no phantom field", 256, 1000.0, false},
                            {"256, 1000 Hz/px, coherent fit", 256, 1000.0, true, true},
                            {"256, 1000 Hz/px, in the phantom", 256, 1000.0, true, true, true},
                            {"128 x 2.5 mm, 250 Hz/px, coherent", 128, 250.0, true, true},
                            {"128, 250 Hz/px, in the phantom", 128, 250.0, true, true, true}};
  for (const Config& c : configs) run_config(world, c, positions);
  std::printf("fit target: < 5 ms per projection\n");
  return 0;
}

}  // namespace
}  // namespace mrnav::sim

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::max(1, std::atoi(argv[1])) : 40;
  std::printf("projection_localize_bench: %s, %d positions per case\n", mrnav::bench::machine_line().c_str(), n);
  return mrnav::sim::run(n);
}
