// Reading one 256x256x128 16-bit MR series from disk: mrnav's DCMTK-based
// reader against ITK 5.2's GDCM series reader, in the same process on the same
// files (STYLE.md, Benchmarks). Items are voxels; times are wall time because
// mrnav reads with std::threads and CPU time would count only the main thread.
// Both peers read from the page cache (the series was just written), so this
// measures parsing and decoding, not the disk.

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <span>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <itkGDCMImageIO.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImage.h>
#include <itkImageSeriesReader.h>

#include "bench/peer_report.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "core/volume.hpp"
#include "mri/dicom_series.hpp"
#include "mri/dicom_writer.hpp"
#include "mri/phantom_volume.hpp"

namespace {

namespace fs = std::filesystem;
using ItkImage = itk::Image<float, 3>;

constexpr std::array<std::size_t, 3> kDims{256, 256, 128};
constexpr double kVoxels = static_cast<double>(kDims[0] * kDims[1] * kDims[2]);
// Stored values are integers and neither side rescales (slope 1): anything
// beyond half a stored step is a real disagreement, not quantisation.
constexpr double kVoxelTolerance = 0.5;

// The series folder, removed however main() ends.
struct TempSeries {
  fs::path folder = fs::temp_directory_path() / ("mrnav-bench-" + std::to_string(::getpid()));
  TempSeries() {
    // Oblique (0.3 rad) and anisotropic, so geometry handling is exercised, not just axial stacks.
    const mrnav::VolumeGeometry geometry =
        mrnav::mri::centred_geometry(kDims, Eigen::Vector3d(0.9e-3, 0.9e-3, 1.5e-3), 0.3);
    const mrnav::Volume<float> phantom = mrnav::mri::make_phantom_volume(geometry);
    mrnav::Volume<std::uint16_t> stored(geometry);
    std::transform(phantom.voxels().begin(), phantom.voxels().end(), stored.voxels().begin(),
                   [](float v) { return static_cast<std::uint16_t>(std::clamp(std::lround(v), 0L, 65535L)); });
    mrnav::mri::write_dicom_series(stored, folder);
  }
  ~TempSeries() {
    std::error_code ignored;
    fs::remove_all(folder, ignored);
  }
  TempSeries(const TempSeries&) = delete;
  TempSeries& operator=(const TempSeries&) = delete;
};

// mrnav: scan (headers, grouping, geometry) then read the one series found.
// threads = 0: all hardware threads (mrnav's default).
mrnav::Volume<float> read_mrnav(const fs::path& folder, unsigned threads = 0) {
  mrnav::mri::DicomReadOptions options;
  options.threads = threads;
  const std::vector<fs::path> paths{folder};
  const mrnav::mri::DicomScan scan = mrnav::mri::scan_dicom(paths, options);
  if (scan.series.size() != 1) {
    throw mrnav::Error(mrnav::ErrorCode::kInternal, folder.string() + ": expected one series, mrnav found " +
                                                        std::to_string(scan.series.size()));
  }
  return mrnav::mri::read_volume(scan.series.front(), options);
}

// ITK's counterpart of the scan: parse every file, group by series, sort by position.
std::vector<std::string> itk_file_names(const fs::path& folder) {
  auto names = itk::GDCMSeriesFileNames::New();
  names->SetDirectory(folder.string());
  const std::vector<std::string>& uids = names->GetSeriesUIDs();
  if (uids.size() != 1) {
    throw mrnav::Error(mrnav::ErrorCode::kInternal, folder.string() + ": expected one series, ITK found " +
                                                        std::to_string(uids.size()));
  }
  return names->GetFileNames(uids.front());
}

ItkImage::Pointer itk_read(const std::vector<std::string>& files) {
  auto reader = itk::ImageSeriesReader<ItkImage>::New();
  reader->SetImageIO(itk::GDCMImageIO::New());
  reader->SetFileNames(files);
  reader->Update();  // throws itk::ExceptionObject (a std::exception) on failure
  return reader->GetOutput();
}

void bm_mrnav(benchmark::State& state, const fs::path& folder, unsigned threads) {
  for (auto _ : state) {
    const mrnav::Volume<float> volume = read_mrnav(folder, threads);
    benchmark::DoNotOptimize(volume.voxels().data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kVoxels));
}

void bm_itk(benchmark::State& state, const fs::path& folder) {
  for (auto _ : state) {
    const ItkImage::Pointer image = itk_read(itk_file_names(folder));
    benchmark::DoNotOptimize(image->GetBufferPointer());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kVoxels));
}

// ITK's pixel read alone, for seeing how much of its time goes to file discovery.
void bm_itk_read_only(benchmark::State& state, const fs::path& folder) {
  const std::vector<std::string> files = itk_file_names(folder);
  for (auto _ : state) {
    const ItkImage::Pointer image = itk_read(files);
    benchmark::DoNotOptimize(image->GetBufferPointer());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kVoxels));
}

double max_abs_difference(std::span<const float> a, std::span<const float> b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(double{a[i]} - double{b[i]}));
  return worst;
}

// One untimed read by each peer: same grid (size, spacing, origin, direction) and voxels?
bool volumes_agree(const fs::path& folder) {
  const mrnav::Volume<float> ours = read_mrnav(folder);
  const ItkImage::Pointer image = itk_read(itk_file_names(folder));
  // ITK's geometry is in mm (DICOM's unit); convert once into mrnav's SI VolumeGeometry.
  mrnav::VolumeGeometry theirs;
  const auto size = image->GetLargestPossibleRegion().GetSize();
  for (unsigned a = 0; a < 3; ++a) {
    theirs.dims[a] = size[a];
    theirs.spacing_m[a] = mrnav::units::mm_to_m(image->GetSpacing()[a]);
    theirs.origin_m[a] = mrnav::units::mm_to_m(image->GetOrigin()[a]);
    for (unsigned b = 0; b < 3; ++b) theirs.direction(a, b) = image->GetDirection()(a, b);
  }
  const mrnav::VolumeGeometry& g = ours.geometry();
  const bool same_dims = theirs.dims == g.dims;
  const double voxel_diff =
      same_dims ? max_abs_difference(ours.voxels(), {image->GetBufferPointer(), theirs.voxel_count()}) : NAN;
  const bool ok = same_dims && theirs.approx_equal(g) && voxel_diff <= kVoxelTolerance;
  std::printf(
      "cross-check mrnav vs ITK-GDCM: dims %zux%zux%zu vs %zux%zux%zu, max |d spacing| %.3g m, "
      "max |d origin| %.3g m, max |d direction| %.3g, max |d voxel| %.3g: %s\n",
      g.dims[0], g.dims[1], g.dims[2], theirs.dims[0], theirs.dims[1], theirs.dims[2],
      (g.spacing_m - theirs.spacing_m).cwiseAbs().maxCoeff(), (g.origin_m - theirs.origin_m).cwiseAbs().maxCoeff(),
      (g.direction - theirs.direction).cwiseAbs().maxCoeff(), voxel_diff, ok ? "agree" : "DISAGREE");
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  try {
    const TempSeries series;
    const bool agree = volumes_agree(series.folder);

    // Names without '/' so function_name is the whole name (the reporter keys on it).
    // ITK reads the files on one thread; the 1-thread mrnav run separates mrnav's
    // per-file cost from its parallelism.
    const fs::path& folder = series.folder;
    for (auto* b : {benchmark::RegisterBenchmark("mrnav_scan_and_read", bm_mrnav, folder, 0u),
                    benchmark::RegisterBenchmark("mrnav_scan_and_read_1thread", bm_mrnav, folder, 1u),
                    benchmark::RegisterBenchmark("itk_gdcm_names_and_read", bm_itk, folder),
                    benchmark::RegisterBenchmark("itk_gdcm_read_precomputed_names", bm_itk_read_only, folder)}) {
      b->UseRealTime()->Unit(benchmark::kMillisecond);
    }
    mrnav::bench::CollectingReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    benchmark::Shutdown();

    const double ours = reporter.items_per_s("mrnav_scan_and_read");
    const double theirs = reporter.items_per_s("itk_gdcm_names_and_read");
    std::printf("ratio mrnav/ITK-GDCM voxels/s: %.2f (mrnav %.1f Mvox/s, ITK %.1f Mvox/s, CPU: %s)\n", ours / theirs,
                ours * 1e-6, theirs * 1e-6, mrnav::bench::cpu_model().c_str());
    return agree ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dicom_read_bench: %s\n", e.what());
    return 1;
  }
}
