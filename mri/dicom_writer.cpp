#include "mri/dicom_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>

#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dctk.h>

#include "core/error.hpp"
#include "core/staged_output.hpp"
#include "core/units.hpp"

namespace mrnav::mri {
namespace fs = std::filesystem;

std::string format_decimal_string(double value) {
  char buf[64];
  for (int precision = 15; precision > 0; --precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, value);
    if (std::strlen(buf) <= 16) return buf;
  }
  throw Error(ErrorCode::kInternal, "cannot format " + std::to_string(value) + " as a DICOM DS");
}

namespace {

std::string new_uid(const char* root) {
  char buf[100];
  dcmGenerateUniqueIdentifier(buf, root);
  return buf;
}

std::string ds_list(std::initializer_list<double> values) {
  std::string out;
  for (double v : values) out += (out.empty() ? "" : "\\") + format_decimal_string(v);
  return out;
}

void put(DcmDataset& ds, const DcmTagKey& tag, const std::string& value, const fs::path& file) {
  const OFCondition cond = ds.putAndInsertString(tag, value.c_str());
  if (cond.bad()) {
    throw Error(ErrorCode::kInternal, file.string() + ": cannot set " + DcmTag(tag).getTagName() + " (" + cond.text() + ")");
  }
}

struct SeriesConstants {
  std::string study_uid, series_uid, frame_uid, date, time;
};

SeriesConstants series_constants(const DicomMetadata& meta) {
  SeriesConstants c;
  c.study_uid = meta.study_uid.empty() ? new_uid(SITE_STUDY_UID_ROOT) : meta.study_uid;
  c.series_uid = meta.series_uid.empty() ? new_uid(SITE_SERIES_UID_ROOT) : meta.series_uid;
  c.frame_uid = meta.frame_of_reference_uid.empty() ? new_uid(SITE_INSTANCE_UID_ROOT) : meta.frame_of_reference_uid;
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char date[16], time[16];
  std::strftime(date, sizeof date, "%Y%m%d", &tm);
  std::strftime(time, sizeof time, "%H%M%S", &tm);
  c.date = date;
  c.time = time;
  return c;
}

// Stored = (value - intercept) / slope, so value = stored * slope + intercept.
struct Rescale {
  double slope = 1.0, intercept = 0.0;
  bool written = false;
};

// A frame of a dynamic series: its temporal position (1-based) of `count`, at `time_s` after the first.
struct TimePoint {
  std::size_t position = 0, count = 0;
  double time_s = 0.0;
};

// TM text (HHMMSS.FFFFFF) of a base HHMMSS plus seconds, wrapping at midnight.
std::string time_after(const std::string& hhmmss, double seconds) {
  const int base = std::stoi(hhmmss.substr(0, 2)) * 3600 + std::stoi(hhmmss.substr(2, 2)) * 60 + std::stoi(hhmmss.substr(4, 2));
  double t = std::fmod(base + seconds, 86400.0);
  const int h = static_cast<int>(t / 3600);
  t -= h * 3600;
  const int m = static_cast<int>(t / 60);
  t -= m * 60;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02d%02d%09.6f", h, m, t);
  return buf;
}

// One file per slice of the grid `g` (the stored 16-bit voxels, whatever type they came from) into
// the staging folder; files are listed under `folder`, their final place.
void write_slice_files(const VolumeGeometry& g, const std::uint16_t* stored, const Rescale& rescale, double window_low,
                       double window_high, const fs::path& staging, const fs::path& folder, const SeriesConstants& c,
                       const DicomWriteOptions& options, const TimePoint* time_point, WrittenSeries& written) {
  if (g.voxel_count() == 0) throw Error(ErrorCode::kInvalidInput, folder.string() + ": cannot write an empty volume");
  if (g.dims[0] > 65535 || g.dims[1] > 65535) throw Error(ErrorCode::kInvalidInput, folder.string() + ": slices larger than 65535 pixels");
  const Eigen::Vector3d row = g.direction.col(0), col = g.direction.col(1);
  if (std::abs(row.norm() - 1) > 1e-6 || std::abs(col.norm() - 1) > 1e-6 || std::abs(row.dot(col)) > 1e-6) {
    throw Error(ErrorCode::kInvalidInput, folder.string() + ": the first two voxel axes must be orthonormal for DICOM");
  }
  const DicomMetadata& meta = options.meta;
  const Eigen::Vector3d step = g.direction.col(2) * g.spacing_m[2];
  const Eigen::Vector3d normal = row.cross(col);
  const std::size_t slice_voxels = g.dims[0] * g.dims[1];
  for (std::size_t k = 0; k < g.dims[2]; ++k) {
    char name[48];
    if (time_point) std::snprintf(name, sizeof name, "frame_%04zu_slice_%04zu.dcm", time_point->position, k + 1);
    else std::snprintf(name, sizeof name, "slice_%04zu.dcm", k + 1);
    const fs::path file = staging / name;
    DcmFileFormat ff;
    DcmDataset& ds = *ff.getDataset();
    auto set = [&](const DcmTagKey& tag, const std::string& value) { put(ds, tag, value, file); };
    set(DCM_SOPClassUID, UID_MRImageStorage);
    set(DCM_SOPInstanceUID, new_uid(SITE_INSTANCE_UID_ROOT));
    set(DCM_StudyInstanceUID, c.study_uid);
    set(DCM_SeriesInstanceUID, c.series_uid);
    set(DCM_FrameOfReferenceUID, c.frame_uid);
    set(DCM_Modality, "MR");
    set(DCM_ImageType, "DERIVED\\PRIMARY\\OTHER");
    set(DCM_Manufacturer, meta.manufacturer.empty() ? "mrnav" : meta.manufacturer);
    set(DCM_PatientName, options.patient_name);
    set(DCM_PatientID, options.patient_id);
    set(DCM_PatientBirthDate, "");
    set(DCM_PatientSex, "");
    set(DCM_StudyDate, c.date);
    set(DCM_StudyTime, c.time);
    set(DCM_SeriesDate, c.date);
    set(DCM_SeriesTime, c.time);
    set(DCM_ContentDate, c.date);
    set(DCM_ContentTime, c.time);
    // acquisition_time may hold a DT (YYYYMMDDhhmmss...) from AcquisitionDateTime: TM wants the time part.
    const std::string& t = meta.acquisition_time;
    if (time_point) {
      // A dynamic series: the frames share positions and differ in time (read back split by it).
      set(DCM_AcquisitionTime, time_after(c.time, time_point->time_s));
      set(DCM_ContentTime, time_after(c.time, time_point->time_s));
      set(DCM_TemporalPositionIdentifier, std::to_string(time_point->position));
      set(DCM_NumberOfTemporalPositions, std::to_string(time_point->count));
      // Not TriggerTime: it is conditional on cardiac or other triggering (dciodvfy), which a
      // dynamic series of mrnav does not have; the frame's time is its AcquisitionTime.
    } else {
      set(DCM_AcquisitionTime, t.empty() ? c.time : (t.size() > 8 && t.find('.') != 6 ? t.substr(8) : t));
    }
    set(DCM_ReferringPhysicianName, "");
    set(DCM_StudyID, "1");
    set(DCM_AccessionNumber, "");
    set(DCM_SeriesNumber, std::to_string(meta.series_number > 0 ? meta.series_number : 1));
    set(DCM_InstanceNumber, std::to_string(written.files.size() + 1));
    set(DCM_SeriesDescription, meta.series_description.empty() ? "mrnav" : meta.series_description);
    // Research mode unless the caller names the class (GR, SE): `mrnav localize` reads it as the sequence type.
    set(DCM_ScanningSequence, meta.scanning_sequence.empty() ? "RM" : meta.scanning_sequence);
    if (!meta.echo_pulse_sequence.empty()) set(DCM_EchoPulseSequence, meta.echo_pulse_sequence);
    // ROW | COL: where the readout runs (COL: phase encoded down the columns, readout along the rows).
    if (!meta.phase_encoding_direction.empty()) set(DCM_InPlanePhaseEncodingDirection, meta.phase_encoding_direction);
    set(DCM_SequenceVariant, meta.sequence_variant.empty() ? "NONE" : meta.sequence_variant);
    set(DCM_ScanOptions, meta.scan_options);
    // 2D | 3D when the caller knows it (model-based localisation reads it); else unknown: the volume
    // may come from any acquisition.
    set(DCM_MRAcquisitionType, meta.acquisition_type);
    if (!meta.sequence_name.empty()) set(DCM_SequenceName, meta.sequence_name);
    auto set_known = [&](const DcmTagKey& tag, double value) {
      set(tag, std::isfinite(value) ? format_decimal_string(value) : std::string());
    };
    set_known(DCM_EchoTime, units::s_to_ms(meta.echo_time_s));
    set_known(DCM_RepetitionTime, units::s_to_ms(meta.repetition_time_s));
    set_known(DCM_FlipAngle, units::rad_to_deg(meta.flip_angle_rad));
    set_known(DCM_PixelBandwidth, meta.pixel_bandwidth_Hz_per_pixel);
    set_known(DCM_MagneticFieldStrength, meta.field_strength_T);
    set(DCM_EchoTrainLength, std::to_string(std::max(1, meta.echo_train_length)));
    set(DCM_PositionReferenceIndicator, "");
    // General Series, type 2C: PatientPosition for MR without a patient orientation code sequence
    // (mrnav's frame is the scanner's LPS, the patient head first supine); Laterality, empty:
    // no paired body part is imaged.
    set(DCM_PatientPosition, "HFS");
    set(DCM_Laterality, "");

    const Eigen::Vector3d ipp_mm = (g.origin_m + step * static_cast<double>(k)) * 1e3;
    set(DCM_ImagePositionPatient, ds_list({ipp_mm[0], ipp_mm[1], ipp_mm[2]}));
    set(DCM_ImageOrientationPatient, ds_list({row[0], row[1], row[2], col[0], col[1], col[2]}));
    // PixelSpacing is (between rows, between columns) = (spacing j, spacing i).
    set(DCM_PixelSpacing, ds_list({units::m_to_mm(g.spacing_m[1]), units::m_to_mm(g.spacing_m[0])}));
    set(DCM_SliceThickness, format_decimal_string(units::m_to_mm(std::abs(step.dot(normal)))));
    set(DCM_SpacingBetweenSlices, format_decimal_string(units::m_to_mm(std::abs(step.dot(normal)))));
    set(DCM_SliceLocation, format_decimal_string(ipp_mm.dot(normal)));

    set(DCM_SamplesPerPixel, "1");
    set(DCM_PhotometricInterpretation, "MONOCHROME2");
    ds.putAndInsertUint16(DCM_Rows, static_cast<Uint16>(g.dims[1]));
    ds.putAndInsertUint16(DCM_Columns, static_cast<Uint16>(g.dims[0]));
    ds.putAndInsertUint16(DCM_BitsAllocated, 16);
    ds.putAndInsertUint16(DCM_BitsStored, 16);
    ds.putAndInsertUint16(DCM_HighBit, 15);
    ds.putAndInsertUint16(DCM_PixelRepresentation, 0);
    if (rescale.written) {
      set(DCM_RescaleIntercept, format_decimal_string(rescale.intercept));
      set(DCM_RescaleSlope, format_decimal_string(rescale.slope));
      set(DCM_RescaleType, "US");
    }
    set(DCM_WindowCenter, format_decimal_string(0.5 * (window_low + window_high)));
    set(DCM_WindowWidth, format_decimal_string(std::max(1.0, window_high - window_low)));
    const OFCondition pix = ds.putAndInsertUint16Array(DCM_PixelData, stored + k * slice_voxels,
                                                       static_cast<unsigned long>(slice_voxels));
    if (pix.bad()) throw Error(ErrorCode::kInternal, file.string() + ": cannot set pixel data (" + pix.text() + ")");
    const OFCondition cond = ff.saveFile(file.c_str(), EXS_LittleEndianExplicit);
    if (cond.bad()) throw Error(ErrorCode::kInvalidInput, file.string() + ": cannot write (" + cond.text() + ")");
    written.files.push_back(folder / name);
  }
}

WrittenSeries write_series(const VolumeGeometry& g, const std::vector<std::uint16_t>& stored, const Rescale& rescale,
                           double window_low, double window_high, const fs::path& folder,
                           const DicomWriteOptions& options) {
  const SeriesConstants c = series_constants(options.meta);
  StagedPath staged(folder, StagedPath::Kind::kDirectory);
  WrittenSeries written{folder, {}, c.series_uid};
  write_slice_files(g, stored.data(), rescale, window_low, window_high, staged.staging(), folder, c, options, nullptr,
                    written);
  staged.commit();
  return written;
}

// Stored values of finite floats over [lo, hi] in 16 bits.
Rescale float_rescale(double lo, double hi) { return {hi > lo ? (hi - lo) / 65535.0 : 1.0, lo, true}; }

std::vector<std::uint16_t> store(const std::vector<float>& v, const Rescale& rescale) {
  std::vector<std::uint16_t> stored(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double s = std::round((v[i] - rescale.intercept) / rescale.slope);
    stored[i] = static_cast<std::uint16_t>(std::clamp(s, 0.0, 65535.0));
  }
  return stored;
}

void require_finite(const std::vector<float>& v, const fs::path& folder) {
  if (v.empty()) throw Error(ErrorCode::kInvalidInput, folder.string() + ": cannot write an empty volume");
  for (float x : v)
    if (!std::isfinite(x)) throw Error(ErrorCode::kInvalidInput, folder.string() + ": volume holds NaN or infinite voxels");
}

}  // namespace

WrittenSeries write_dicom_series(const Volume<float>& volume, const fs::path& folder, const DicomWriteOptions& options) {
  const auto& v = volume.voxels();
  require_finite(v, folder);
  const auto [lo_it, hi_it] = std::minmax_element(v.begin(), v.end());
  const Rescale rescale = float_rescale(*lo_it, *hi_it);
  return write_series(volume.geometry(), store(v, rescale), rescale, *lo_it, *hi_it, folder, options);
}

WrittenSeries write_dicom_time_series(const std::vector<Volume<float>>& frames, const std::vector<double>& times_s,
                                      const fs::path& folder, const DicomWriteOptions& options) {
  if (frames.empty()) throw Error(ErrorCode::kInvalidInput, folder.string() + ": no frames to write");
  if (times_s.size() != frames.size())
    throw Error(ErrorCode::kInvalidInput, folder.string() + ": " + std::to_string(times_s.size()) + " times for " +
                                              std::to_string(frames.size()) + " frames");
  double lo = INFINITY, hi = -INFINITY;
  for (const Volume<float>& f : frames) {
    require_finite(f.voxels(), folder);
    if (f.dims() != frames.front().dims())
      throw Error(ErrorCode::kInvalidInput, folder.string() + ": frames of different sizes in one series");
    const auto [a, b] = std::minmax_element(f.voxels().begin(), f.voxels().end());
    lo = std::min<double>(lo, *a), hi = std::max<double>(hi, *b);
  }
  const Rescale rescale = float_rescale(lo, hi);  // one scale for all frames: their values compare
  const SeriesConstants c = series_constants(options.meta);
  StagedPath staged(folder, StagedPath::Kind::kDirectory);
  WrittenSeries written{folder, {}, c.series_uid};
  for (std::size_t n = 0; n < frames.size(); ++n) {
    const TimePoint tp{n + 1, frames.size(), times_s[n] - times_s.front()};
    write_slice_files(frames[n].geometry(), store(frames[n].voxels(), rescale).data(), rescale, lo, hi, staged.staging(),
                      folder, c, options, &tp, written);
  }
  staged.commit();
  return written;
}

WrittenSeries write_dicom_series(const Volume<std::uint16_t>& volume, const fs::path& folder,
                                 const DicomWriteOptions& options) {
  const auto& v = volume.voxels();
  if (v.empty()) throw Error(ErrorCode::kInvalidInput, folder.string() + ": cannot write an empty volume");
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return write_series(volume.geometry(), v, Rescale{}, *lo, *hi, folder, options);
}

}  // namespace mrnav::mri
