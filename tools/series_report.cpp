#include "tools/series_report.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "core/units.hpp"

namespace mrnav::tools {
namespace {

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

std::string triple_mm(const Eigen::Vector3d& v_m, int digits) {
  return fixed(units::m_to_mm(v_m[0]), digits) + "," + fixed(units::m_to_mm(v_m[1]), digits) + "," +
         fixed(units::m_to_mm(v_m[2]), digits);
}

}  // namespace

nlohmann::json series_json(const mri::DicomSeries& s) {
  const VolumeGeometry& g = s.geometry;
  nlohmann::json direction = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) direction.push_back({g.direction(r, 0), g.direction(r, 1), g.direction(r, 2)});
  nlohmann::json positions = nlohmann::json::array();
  for (double p : s.positions_m) positions.push_back(units::m_to_mm(p));
  return {
      {"series_uid", s.uid},
      {"label", s.label},
      {"readable", s.readable()},
      {"description", s.meta.series_description},
      {"series_number", s.meta.series_number},
      {"modality", s.meta.modality},
      {"manufacturer", s.meta.manufacturer},
      {"sequence_name", s.meta.sequence_name},
      {"acquisition_time", s.meta.acquisition_time},
      {"dims", {g.dims[0], g.dims[1], g.dims[2]}},
      {"spacing_mm", {units::m_to_mm(g.spacing_m[0]), units::m_to_mm(g.spacing_m[1]), units::m_to_mm(g.spacing_m[2])}},
      {"origin_mm", {units::m_to_mm(g.origin_m[0]), units::m_to_mm(g.origin_m[1]), units::m_to_mm(g.origin_m[2])}},
      {"direction", direction},
      {"slice_positions_mm", positions},
      {"te_ms", number_or_null(units::s_to_ms(s.meta.echo_time_s))},
      {"tr_ms", number_or_null(units::s_to_ms(s.meta.repetition_time_s))},
      {"flip_deg", number_or_null(units::rad_to_deg(s.meta.flip_angle_rad))},
      {"pixel_bandwidth_hz_per_pixel", number_or_null(s.meta.pixel_bandwidth_Hz_per_pixel)},
      {"field_strength_t", number_or_null(s.meta.field_strength_T)},
      {"transfer_syntax", s.frames.empty() ? "" : s.frames.front().transfer_syntax},
      {"problems", s.problems},
      {"notes", s.notes},
      {"files", s.file_count},
      {"frames", s.frames.size()},
  };
}

void print_series_table(const mri::DicomScan& scan, std::ostream& out) {
  out << std::left << std::setw(4) << "#" << std::setw(28) << "description" << std::setw(14) << "dims"
      << std::setw(20) << "spacing mm" << std::setw(26) << "origin mm" << std::setw(18) << "orientation" << std::setw(14)
      << "TE/TR ms" << std::setw(6) << "files" << "series\n";
  int index = 0;
  for (const auto& s : scan.series) {
    const auto& g = s.geometry;
    std::string description = s.meta.series_description.substr(0, 26);
    if (description.empty()) description = "-";
    out << std::left << std::setw(4) << ++index << std::setw(28) << description << std::setw(14)
        << (std::to_string(g.dims[0]) + "x" + std::to_string(g.dims[1]) + "x" + std::to_string(g.dims[2]))
        << std::setw(20) << triple_mm(g.spacing_m, 3) << std::setw(26) << triple_mm(g.origin_m, 1) << std::setw(18)
        << (s.frames.empty() ? "-" : mri::orientation_name(s.frames.front())) << std::setw(14)
        << (fixed(units::s_to_ms(s.meta.echo_time_s), 1) + "/" + fixed(units::s_to_ms(s.meta.repetition_time_s), 0))
        << std::setw(6) << s.file_count << (s.uid.empty() ? "(no SeriesInstanceUID)" : s.name()) << "\n";
    for (const auto& p : s.problems) out << "      REFUSED: " << p << "\n";
    for (const auto& n : s.notes) out << "      note: " << n << "\n";
  }
  out << scan.series.size() << " series in " << scan.files_seen << " files; " << scan.non_dicom_files
      << " non-DICOM files ignored; " << scan.skipped.size() << " unreadable DICOM files skipped\n";
  for (const auto& s : scan.skipped) out << "      skipped: " << s << "\n";
}

}  // namespace mrnav::tools
