// mrnav demo: the main job on its embedded default. Until `mrnav simulate`
// exists, this is the most complete job that does: a DICOM series round trip.

#include <chrono>
#include <cmath>
#include <iostream>

#include "core/error.hpp"
#include "core/nrrd.hpp"
#include "core/units.hpp"
#include "mri/dicom_series.hpp"
#include "mri/dicom_writer.hpp"
#include "mri/phantom_volume.hpp"
#include "tools/commands.hpp"
#include "tools/series_report.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

struct DemoOptions {
  fs::path out = "mrnav-demo";
};

int run_demo(const DemoOptions& o) {
  std::cout << "mrnav demo: the navigation simulation does not exist yet, so this runs the most complete job that "
               "does: an oblique MR DICOM series written, read back with its geometry checked, and exported to NRRD\n";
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
