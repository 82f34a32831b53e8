#include "mri/localize_readout.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "core/error.hpp"
#include "mri/dicom_series.hpp"
#include "mri/sequence_kind.hpp"

namespace mrnav::mri {
namespace fs = std::filesystem;
namespace {

std::vector<std::string> split_values(const std::string& multi) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= multi.size()) {
    const std::size_t end = std::min(multi.find('\\', start), multi.size());
    std::string v = multi.substr(start, end - start);
    v.erase(std::remove(v.begin(), v.end(), ' '), v.end());
    if (!v.empty()) out.push_back(v);
    start = end + 1;
  }
  return out;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool starts_with(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

std::string sequence_type_from_name(const std::string& sequence_name) {
  std::string n = lower(sequence_name);
  n.erase(0, n.find_first_not_of("*"));  // Siemens marks some names with a leading '*'
  // Turbo/fast spin echo and echo planar first: "tse", "fse", "epfid", "epse" must not read as se or fl.
  if (starts_with(n, "tse") || starts_with(n, "fse") || starts_with(n, "ssfse") || starts_with(n, "haste") ||
      starts_with(n, "ep") || starts_with(n, "tfl") || starts_with(n, "tir"))
    return {};
  if (starts_with(n, "gre") || starts_with(n, "fl")) return "gre";
  if (starts_with(n, "se")) return "se";
  return {};
}

// The single-shot FSE and balanced SSFP names (mrnav's builders, Siemens HASTE/TrueFISP, GE SSFSE/FIESTA):
// each has its own stored bias, refining the spin-echo or gradient-echo class of the other tags.
std::string specific_type_from_name(const std::string& sequence_name) {
  std::string n = lower(sequence_name);
  n.erase(0, n.find_first_not_of("*"));
  if (starts_with(n, "ssfse") || starts_with(n, "haste")) return "ssfse";
  if (starts_with(n, "bssfp") || starts_with(n, "trufi") || starts_with(n, "tfi") || starts_with(n, "fiesta")) return "bssfp";
  return {};
}

// The class ("gre" | "se") a specific type belongs to.
std::string class_of(const std::string& specific) { return sequence_kind(specific).spin_echo ? "se" : "gre"; }

const char* axis_name(int axis) { return axis == 0 ? "x" : axis == 1 ? "y" : "z"; }

}  // namespace

static std::string sequence_class_from_dicom(const std::string& echo_pulse_sequence, const std::string& scanning_sequence,
                                     const std::string& sequence_name, std::string& note) {
  if (echo_pulse_sequence == "GRADIENT" || echo_pulse_sequence == "SPIN") {
    note = "EchoPulseSequence " + echo_pulse_sequence;
    return echo_pulse_sequence == "GRADIENT" ? "gre" : "se";
  }
  const std::vector<std::string> scanning = split_values(scanning_sequence);
  const auto has = [&](const char* v) { return std::find(scanning.begin(), scanning.end(), v) != scanning.end(); };
  if (has("EP")) {
    note = "ScanningSequence " + scanning_sequence + " is echo planar (its off-resonance shift runs along the phase encoding)";
    return {};
  }
  if (has("GR") != has("SE")) {
    note = "ScanningSequence " + scanning_sequence;
    return has("GR") ? "gre" : "se";
  }
  const std::string specific = specific_type_from_name(sequence_name);
  if (!specific.empty()) {
    note = "SequenceName " + sequence_name;
    return specific;
  }
  const std::string by_name = sequence_type_from_name(sequence_name);
  if (!by_name.empty()) {
    note = "SequenceName " + sequence_name;
    return by_name;
  }
  note = "sequence type unknown (EchoPulseSequence \"" + echo_pulse_sequence + "\", ScanningSequence \"" + scanning_sequence +
         "\", SequenceName \"" + sequence_name + "\"); pass --sequence gre|se|ssfse|bssfp";
  return {};
}

std::string sequence_type_from_dicom(const std::string& echo_pulse_sequence, const std::string& scanning_sequence,
                                     const std::string& sequence_name, std::string& note) {
  const std::string type = sequence_class_from_dicom(echo_pulse_sequence, scanning_sequence, sequence_name, note);
  const std::string specific = specific_type_from_name(sequence_name);
  if ((type == "gre" || type == "se") && !specific.empty() && class_of(specific) == type) {
    note += ", SequenceName " + sequence_name;
    return specific;
  }
  return type;
}

void validate(const ReadoutOverrides& o) {
  static const char* const kAxes[] = {"x", "y", "z", "-x", "-y", "-z", "+x", "+y", "+z", "none"};
  if (o.axis && std::none_of(std::begin(kAxes), std::end(kAxes), [&](const char* a) { return *o.axis == a; }))
    throw Error(ErrorCode::kInvalidInput, "--readout-axis \"" + *o.axis + "\": expected x, y, z, -x, -y, -z or none");
  if (o.bandwidth_Hz_per_px && !(std::isfinite(*o.bandwidth_Hz_per_px) && *o.bandwidth_Hz_per_px > 0.0))
    throw Error(ErrorCode::kInvalidInput,
                "--bandwidth-hz-per-px " + std::to_string(*o.bandwidth_Hz_per_px) + ": expected a positive number of Hz per pixel");
  if (o.sequence_type) sequence_kind(*o.sequence_type, "--sequence");
}

ReadoutInfo readout_unknown(const std::string& why) {
  ReadoutInfo info;
  info.axis_note = info.bandwidth_note = info.sequence_note = why;
  return info;
}

ReadoutInfo readout_from_dicom(const fs::path& path, const VolumeGeometry& g) {
  const DicomScan scan = scan_dicom(path);
  const DicomSeries* series = nullptr;
  for (const DicomSeries& s : scan.series)
    if (s.readable() && !s.frames.empty()) series = series == nullptr ? &s : series;
  if (series == nullptr) return readout_unknown("no readable DICOM series to read the readout tags from");
  return readout_from_series(*series, g);
}

ReadoutInfo readout_from_series(const DicomSeries& series, const VolumeGeometry& g) {
  ReadoutInfo info;
  if (series.frames.empty()) return readout_unknown("the series has no frames to read the readout tags from");
  // The tags as read with the series (mri/dicom_frame.cpp, functional groups searched too).
  const DicomFrame& frame = series.frames.front();
  const DicomMetadata& tags = frame.meta;

  // Readout direction from the phase-encoding direction and the frame's orientation.
  const std::string& pe = tags.phase_encoding_direction;
  if (pe == "COL" || pe == "ROW") {
    const Eigen::Vector3d read = pe == "COL" ? frame.row_direction : frame.column_direction;
    for (int a = 0; a < 3; ++a) {
      const double c = g.direction.col(a).dot(read);
      if (std::abs(c) > 0.99) info.axis = a, info.sign = c > 0 ? 1.0 : -1.0;
    }
    info.axis_note = info.axis < 0 ? "the readout (InPlanePhaseEncodingDirection " + pe + ") runs along no volume axis"
                                   : std::string(info.sign < 0 ? "-" : "") + axis_name(info.axis) +
                                         " from InPlanePhaseEncodingDirection " + pe + " and ImageOrientationPatient";
  } else {
    info.axis_note = pe.empty() ? "no InPlanePhaseEncodingDirection (0018,1312); pass --readout-axis"
                                : "InPlanePhaseEncodingDirection \"" + pe + "\" is neither ROW nor COL; pass --readout-axis";
  }

  const double bw = series.meta.pixel_bandwidth_Hz_per_pixel;
  if (std::isfinite(bw) && bw > 0.0) {
    info.bandwidth_Hz_per_px = bw;
    info.bandwidth_note = "PixelBandwidth";
  } else {
    info.bandwidth_note = "no PixelBandwidth (0018,0095); pass --bandwidth-hz-per-px";
  }

  info.sequence_type =
      sequence_type_from_dicom(tags.echo_pulse_sequence, tags.scanning_sequence, tags.sequence_name, info.sequence_note);
  return info;
}

ReadoutInfo apply_overrides(ReadoutInfo info, const ReadoutOverrides& o) {
  validate(o);
  if (o.axis) {
    if (*o.axis == "none") {
      info.axis = -1;
      info.axis_note = "--readout-axis none";
    } else {
      const std::string& a = *o.axis;
      info.sign = a[0] == '-' ? -1.0 : 1.0;
      info.axis = a.back() - 'x';
      info.axis_note = "--readout-axis";
    }
  }
  if (o.bandwidth_Hz_per_px) {
    info.bandwidth_Hz_per_px = *o.bandwidth_Hz_per_px;
    info.bandwidth_note = "--bandwidth-hz-per-px";
  }
  if (o.sequence_type) {
    info.sequence_type = *o.sequence_type;
    info.sequence_note = "--sequence";
  }
  return info;
}

ReadoutCorrection apply_readout_correction(CapsuleLocalizer& localizer, const ReadoutInfo& info, const VolumeGeometry& g) {
  ReadoutCorrection out;
  std::vector<std::string> missing;
  if (info.axis < 0) missing.push_back("readout axis: " + info.axis_note);
  if (!(info.bandwidth_Hz_per_px > 0.0)) missing.push_back("bandwidth: " + info.bandwidth_note);
  if (info.sequence_type.empty()) missing.push_back("sequence: " + info.sequence_note);
  if (!missing.empty()) {
    out.note = "no readout correction; ";
    for (std::size_t i = 0; i < missing.size(); ++i) out.note += (i ? "; " : "") + missing[i];
    return out;
  }
  const std::optional<double> px = localizer.readout_bias_px(info.sequence_type, info.bandwidth_Hz_per_px);
  if (!px) {
    out.note = "no readout correction: the model stores no readout bias for " + info.sequence_type;
    return out;
  }
  const Eigen::Vector3d read = info.direction(g);
  localizer.correct_readout_bias(info.sequence_type, read, g.spacing_m[info.axis], info.bandwidth_Hz_per_px);
  out.shift_m = -localizer.position_bias();
  char text[160];
  std::snprintf(text, sizeof text, "%s bias %+.3f px at %.0f Hz/px along %s%s (voxel %.3f mm)", info.sequence_type.c_str(), *px,
                info.bandwidth_Hz_per_px, info.sign < 0 ? "-" : "+", axis_name(info.axis), g.spacing_m[info.axis] * 1e3);
  out.note = std::string(text) + "; readout axis: " + info.axis_note + "; bandwidth: " + info.bandwidth_note +
             "; sequence: " + info.sequence_note;
  return out;
}

json::Json detections_json(const std::vector<CapsuleDetection>& detections, const ReadoutCorrection& correction) {
  json::Json out = detections_json(detections);
  json::Json shift = nullptr;
  if (correction.shift_m) shift = {correction.shift_m->x() * 1e3, correction.shift_m->y() * 1e3, correction.shift_m->z() * 1e3};
  for (std::size_t i = 0; i < out.size(); ++i) {
    const bool fitted = detections[i].method == "model";
    out[i]["readout_correction_mm"] = fitted ? json::Json(nullptr) : shift;
    out[i]["readout_correction_note"] = fitted ? "none: the model's fit places the object itself" : correction.note;
  }
  return out;
}

}  // namespace mrnav::mri
