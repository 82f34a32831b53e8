// mrnav dicom info | convert: MR DICOM series in and out.

#include <algorithm>
#include <iostream>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/nrrd.hpp"
#include "core/opencv_adapt.hpp"
#include "mri/dicom_series.hpp"
#include "mri/dicom_writer.hpp"
#include "tools/commands.hpp"
#include "tools/series_report.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

struct InfoOptions {
  std::vector<fs::path> paths;
  bool json = false;
  mri::DicomReadOptions read;
};

struct ConvertOptions {
  std::vector<fs::path> paths;
  fs::path out;
  std::string format = "nrrd";
  std::string series_uid;  // empty: every series
  mri::DicomReadOptions read;
};

void add_read_flags(CLI::App& cmd, mri::DicomReadOptions& read) {
  cmd.add_flag("--allow-gaps", read.allow_gaps,
               "resample series with missing slices or uneven gaps onto a regular grid instead of refusing them");
  cmd.add_flag("--split-orientations", read.split_orientations,
               "read a series holding several orientations as one series per orientation instead of refusing it");
  cmd.add_option("--threads", read.threads, "threads for reading (0 = all cores)")->default_val(0);
}

int run_info(const InfoOptions& o) {
  const mri::DicomScan scan = mri::scan_dicom(o.paths, o.read);
  if (o.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& s : scan.series) out.push_back(series_json(s));
    std::cout << out.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";  // a path may not be UTF-8
    std::cerr << scan.series.size() << " series in " << scan.files_seen << " files; " << scan.non_dicom_files
              << " non-DICOM files ignored; " << scan.skipped.size() << " unreadable DICOM files skipped\n";
  } else {
    print_series_table(scan, std::cout);
  }
  return 0;
}

// A file-system-safe name for a series: number, description, split label.
std::string output_name(const mri::DicomSeries& s, std::size_t index) {
  std::string name = std::to_string(s.meta.series_number) + "_" +
                     (s.meta.series_description.empty() ? "series" : s.meta.series_description);
  if (!s.label.empty()) name += "_" + s.label;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '.') c = '_';
  }
  return std::to_string(index + 1) + "_" + name;
}

int run_convert(const ConvertOptions& o) {
  const mri::DicomScan scan = mri::scan_dicom(o.paths, o.read);
  std::size_t written = 0, refused = 0, index = 0;
  for (const auto& s : scan.series) {
    const std::size_t this_index = index++;
    if (!o.series_uid.empty() && s.uid != o.series_uid) continue;
    if (!s.readable()) {
      ++refused;
      std::cerr << "mrnav: refused series " << s.name() << ": " << s.problems.front()
                << (s.problems.size() > 1 ? " (and " + std::to_string(s.problems.size() - 1) + " more problems)" : "")
                << "\n";
      continue;
    }
    const Volume<float> volume = mri::read_volume(s, o.read);
    const fs::path target = o.out / output_name(s, this_index);
    if (o.format == "nrrd") {
      write_nrrd(volume, target.string() + ".nrrd");
    } else if (o.format == "png") {
      write_png_slices(volume, target);
    } else {
      mri::DicomWriteOptions w;
      w.meta = s.meta;
      w.meta.series_uid.clear();  // a derived series gets its own UID
      write_dicom_series(volume, target, w);
    }
    ++written;
    log::info("wrote ", target.string());
  }
  std::cerr << "converted " << written << " series to " << o.format << " in " << o.out.string() << "; refused " << refused
            << "\n";
  if (!o.series_uid.empty() && written + refused == 0) {
    throw Error(ErrorCode::kNotFound, "no series with SeriesInstanceUID " + o.series_uid);
  }
  return refused > 0 ? 2 : 0;
}

}  // namespace

void add_dicom_command(CLI::App& app) {
  CLI::App* dicom = app.add_subcommand("dicom", "MR DICOM series: list with geometry and problems, convert");
  dicom->require_subcommand(1);

  auto info = std::make_shared<InfoOptions>();
  CLI::App* info_cmd = dicom->add_subcommand("info", "list the series under PATH: UID, description, dims, spacing (mm), "
                                                     "origin (mm, LPS), orientation, TE/TR (ms), problems");
  info_cmd->add_option("PATH", info->paths, "DICOM files or folders (searched recursively)")->required()->check(CLI::ExistingPath);
  info_cmd->add_flag("--json", info->json, "print a JSON array of series objects on stdout");
  add_read_flags(*info_cmd, info->read);
  info_cmd->callback([info] {
    if (const int rc = run_info(*info); rc != 0) throw CLI::RuntimeError(rc);
  });

  auto convert = std::make_shared<ConvertOptions>();
  CLI::App* convert_cmd = dicom->add_subcommand("convert", "convert each readable series under PATH to DICOM, NRRD "
                                                           "(for 3D Slicer) or per-slice PNG; refused series are named "
                                                           "on stderr and make the exit status 2");
  convert_cmd->add_option("PATH", convert->paths, "DICOM files or folders (searched recursively)")
      ->required()
      ->check(CLI::ExistingPath);
  convert_cmd->add_option("--out", convert->out, "output folder (created; each series is written whole or not at all)")
      ->required();
  convert_cmd->add_option("--format", convert->format, "dicom | nrrd | png")
      ->default_val("nrrd")
      ->check(CLI::IsMember({"dicom", "nrrd", "png"}));
  convert_cmd->add_option("--series", convert->series_uid, "convert only the series with this SeriesInstanceUID");
  add_read_flags(*convert_cmd, convert->read);
  convert_cmd->callback([convert] {
    if (const int rc = run_convert(*convert); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
