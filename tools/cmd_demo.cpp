// mrnav demo: the main job on its embedded default. Until `mrnav simulate`
// exists, it runs the jobs that do: a simulated GRE scan of the thesis'
// ferrofluid capsule (exact Bloch engine) and a DICOM series round trip.

#include <chrono>
#include <cmath>
#include <iostream>

#include "core/error.hpp"
#include "core/nrrd.hpp"
#include "core/units.hpp"
#include "mri/dicom_series.hpp"
#include "mri/dicom_writer.hpp"
#include "mri/phantom_volume.hpp"
#include "mri/sequence_builders.hpp"
#include "sim/scan.hpp"
#include "tools/commands.hpp"
#include "tools/series_report.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

struct DemoOptions {
  fs::path out = "mrnav-demo";
};

// A 64x64 GRE of the ferrofluid capsule example: the artifact the navigation loop will localise.
void run_capsule_scan(const fs::path& out) {
  const sim::Scene scene = sim::read_scene(sim::example_scene("ferrofluid"), "example ferrofluid");
  mri::SequenceParams p;
  p.encoding.matrix = {64, 64, 1};
  p.encoding.fov_m = {0.128, 0.128, 0.005};
  p.encoding.slice_thickness_m = 0.005;
  p.te_s = 0.010;
  p.tr_s = 0.050;
  p.flip_rad = units::deg_to_rad(30.0);
  const mri::BuiltSequence gre = mri::build_gre(p);
  sim::CompileOptions compile;
  compile.ideal_spoiling = true;
  sim::SpinSampling sampling;
  sampling.jitter = 0.0;
  const sim::ScanResult r = sim::run_scan(scene, gre.sequence, gre.encoding, sampling, {}, compile);
  mri::DicomWriteOptions w;
  w.meta.series_description = "mrnav demo ferrofluid capsule GRE";
  w.meta.echo_time_s = gre.te_s;
  w.meta.repetition_time_s = gre.tr_s;
  w.meta.flip_angle_rad = p.flip_rad;
  w.meta.field_strength_T = scene.b0_T;
  mri::write_dicom_series(r.image.magnitude(), out / "capsule_gre", w);
  std::cout << "simulated a 64x64 GRE (TE 10 ms, TR 50 ms, 30 deg) of the ferrofluid capsule: " << r.spins
            << " spins, " << r.engine.spin_steps / r.engine.wall_s / 1e6 << " M spin-steps/s, engine "
            << r.engine.wall_s << " s; wrote " << (out / "capsule_gre").string() << "\n";
}

int run_demo(const DemoOptions& o) {
  std::cout << "mrnav demo: a simulated scan of a magnetic capsule, and an oblique MR DICOM series written, read back "
               "with its geometry checked, and exported to NRRD (the main job, the closed-loop navigation, is "
               "`mrnav simulate`: ./run demo)\n";
  run_capsule_scan(o.out);
  // An oblique, anisotropic grid: 20 deg about x, 0.9 x 0.9 x 2.5 mm.
  const VolumeGeometry grid = mri::centred_geometry({128, 128, 32}, Eigen::Vector3d(0.9e-3, 0.9e-3, 2.5e-3),
                                                    units::deg_to_rad(20.0));
  const Volume<float> phantom = mri::make_phantom_volume(grid);
  mri::DicomWriteOptions w;
  w.meta.series_description = "mrnav demo phantom";
  w.meta.echo_time_s = 0.005;
  w.meta.repetition_time_s = 0.1;
  w.meta.flip_angle_rad = units::deg_to_rad(15);
  w.meta.field_strength_T = 3.0;
  const mri::WrittenSeries written = mri::write_dicom_series(phantom, o.out / "dicom", w);

  const auto t0 = std::chrono::steady_clock::now();
  const mri::DicomScan scan = mri::scan_dicom(written.folder);
  if (scan.series.size() != 1) throw Error(ErrorCode::kInternal, "demo: expected one series back");
  const Volume<float> back = mri::read_volume(scan.series.front());
  const double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  double max_error = 0;
  for (std::size_t i = 0; i < back.voxels().size(); ++i)
    max_error = std::max(max_error, double(std::abs(back.voxels()[i] - phantom.voxels()[i])));
  const bool same_grid = back.geometry().approx_equal(grid, 1e-7, 1e-6);
  write_nrrd(back, o.out / "phantom.nrrd");

  print_series_table(scan, std::cout);
  std::cout << "wrote " << written.files.size() << " DICOM files to " << written.folder.string() << " and "
            << (o.out / "phantom.nrrd").string() << "\n"
            << "read back in " << read_s * 1e3 << " ms: geometry " << (same_grid ? "identical" : "DIFFERENT")
            << " (within 0.1 um), max voxel error " << max_error << " (16-bit quantisation step "
            << 1600.0 / 65535.0 << ")\n";
  return same_grid && max_error <= 1600.0 / 65535.0 ? 0 : 1;
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto options = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand("demo", "run the main job on its embedded default (see README)");
  cmd->add_option("--out", options->out, "output folder")->default_val("mrnav-demo");
  cmd->callback([options] {
    if (const int rc = run_demo(*options); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
