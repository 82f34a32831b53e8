#include "mri/dicom_frame.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <memory>
#include <mutex>

// DCMTK headers define macros; keep them last and only here.
#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dcistrmb.h>
#include <dcmtk/dcmdata/dcrledrg.h>
#include <dcmtk/dcmdata/dctk.h>
#include <dcmtk/dcmjpeg/djdecode.h>
#include <dcmtk/dcmjpls/djdecode.h>
#include <dcmtk/oflog/oflog.h>

#include "core/error.hpp"
#include "core/units.hpp"
#include "core/utf8.hpp"

namespace mrnav::mri {
namespace fs = std::filesystem;

namespace {

void init_dcmtk_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    // mrnav reports bad files itself (naming them); DCMTK's own stderr log would repeat it.
    OFLog::configure(OFLogger::OFF_LOG_LEVEL);
    DcmRLEDecoderRegistration::registerCodecs();
    DJDecoderRegistration::registerCodecs();
    DJLSDecoderRegistration::registerCodecs();
  });
}

// Encapsulated transfer syntaxes the registered decoders handle.
bool decodable(E_TransferSyntax xfer) {
  const DcmXfer x(xfer);
  if (!x.isEncapsulated()) return true;
  switch (xfer) {
    case EXS_RLELossless:
    case EXS_JPEGProcess1:
    case EXS_JPEGProcess2_4:
    case EXS_JPEGProcess14:
    case EXS_JPEGProcess14SV1:
    case EXS_JPEGLSLossless:
    case EXS_JPEGLSLossy:
      return true;
    default:
      return false;
  }
}

std::vector<char> slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::vector<char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

bool is_gzip(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  unsigned char magic[2] = {0, 0};
  in.read(reinterpret_cast<char*>(magic), 2);
  return in.gcount() == 2 && magic[0] == 0x1f && magic[1] == 0x8b;
}

// Inflates a whole gzip file; empty with `error` set when it is corrupt.
std::vector<char> gunzip(const fs::path& file, std::string& error) {
  const std::vector<char> packed = slurp(file);
  std::vector<char> out(std::max<std::size_t>(packed.size() * 4, 1 << 16));
  z_stream z{};
  if (inflateInit2(&z, 15 + 32) != Z_OK) {
    error = "zlib initialisation failed";
    return {};
  }
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(packed.data()));
  z.avail_in = static_cast<uInt>(packed.size());
  int rc = Z_OK;
  while (rc != Z_STREAM_END) {
    if (z.total_out == out.size()) out.resize(out.size() * 2);
    z.next_out = reinterpret_cast<Bytef*>(out.data() + z.total_out);
    z.avail_out = static_cast<uInt>(out.size() - z.total_out);
    rc = inflate(&z, Z_NO_FLUSH);
    if (rc != Z_OK && rc != Z_STREAM_END) {
      error = "gzip data corrupt or truncated";
      inflateEnd(&z);
      return {};
    }
  }
  out.resize(z.total_out);
  inflateEnd(&z);
  return out;
}

// A DICOM file starts with the 128-byte preamble and "DICM", or (old raw
// datasets without meta header) directly with a group 0002/0008 tag.
bool looks_like_dicom(const char* bytes, std::size_t size) {
  if (size >= 132 && std::memcmp(bytes + 128, "DICM", 4) == 0) return true;
  if (size < 8) return false;
  const auto group = static_cast<std::uint16_t>(static_cast<unsigned char>(bytes[0]) |
                                                (static_cast<unsigned char>(bytes[1]) << 8));
  return group == 0x0002 || group == 0x0008;
}

enum class LoadStatus { kOk, kNotDicom, kUnreadable };

// Loads `file` into `ff`. Elements longer than `max_read_length` bytes are
// left on disk until accessed (header pass: pixel data are not read).
LoadStatus load(const fs::path& file, DcmFileFormat& ff, Uint32 max_read_length, std::string& error) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    error = "not a regular file";
    return LoadStatus::kUnreadable;
  }
  if (is_gzip(file)) {
    const std::vector<char> bytes = gunzip(file, error);
    if (!error.empty()) return LoadStatus::kUnreadable;
    if (!looks_like_dicom(bytes.data(), bytes.size())) return LoadStatus::kNotDicom;
    DcmInputBufferStream in;
    in.setBuffer(bytes.data(), static_cast<offile_off_t>(bytes.size()));
    in.setEos();
    ff.transferInit();
    const OFCondition cond = ff.read(in, EXS_Unknown, EGL_noChange, DCM_MaxReadLength);
    ff.transferEnd();
    if (cond.bad()) {
      error = cond.text();
      return LoadStatus::kUnreadable;
    }
    return LoadStatus::kOk;
  }
  {
    std::ifstream in(file, std::ios::binary);
    char head[132] = {};
    in.read(head, sizeof head);
    if (!looks_like_dicom(head, static_cast<std::size_t>(in.gcount()))) return LoadStatus::kNotDicom;
  }
  const OFCondition cond = ff.loadFile(file.c_str(), EXS_Unknown, EGL_noChange, max_read_length, ERM_autoDetect);
  if (cond.bad()) {
    error = cond.text();
    return LoadStatus::kUnreadable;
  }
  return LoadStatus::kOk;
}

constexpr int kMaxFramesPerFile = 1 << 16;

// A string value as valid UTF-8 without its padding spaces; `search_into_sub` also looks
// inside sequences (functional groups).
std::string string_value(DcmItem* item, const DcmTagKey& tag, bool search_into_sub) {
  OFString value;
  if (item == nullptr || item->findAndGetOFStringArray(tag, value, search_into_sub ? OFTrue : OFFalse).bad()) return {};
  const std::string s = valid_utf8(value.c_str());
  const auto first = s.find_first_not_of(' ');
  const auto last = s.find_last_not_of(' ');
  return first == std::string::npos ? std::string() : s.substr(first, last - first + 1);
}

std::string text(DcmItem* item, const DcmTagKey& tag) { return string_value(item, tag, false); }

// The first occurrence of `tag` anywhere in the dataset, functional groups included.
std::string nested_text(DcmItem* item, const DcmTagKey& tag) { return string_value(item, tag, true); }

std::optional<double> number(DcmItem* item, const DcmTagKey& tag, unsigned long pos = 0) {
  Float64 v = 0;
  if (item == nullptr || item->findAndGetFloat64(tag, v, pos).bad() || !std::isfinite(v)) return std::nullopt;
  return v;
}

int integer(DcmItem* item, const DcmTagKey& tag, int fallback = 0) {
  Sint32 v = 0;
  if (item != nullptr && item->findAndGetSint32(tag, v).good()) return v;
  Uint16 u = 0;
  if (item != nullptr && item->findAndGetUint16(tag, u).good()) return u;
  Uint32 u32 = 0;
  if (item != nullptr && item->findAndGetUint32(tag, u32).good()) return static_cast<int>(u32);
  return fallback;
}

unsigned ushort(DcmItem* item, const DcmTagKey& tag, unsigned fallback = 0) {
  Uint16 v = 0;
  return (item != nullptr && item->findAndGetUint16(tag, v).good()) ? v : fallback;
}

std::string implausible_frame_count(DcmDataset* ds, const DcmXfer& x, int frames, bool has_pixel_data) {
  if (frames > kMaxFramesPerFile)
    return "NumberOfFrames " + std::to_string(frames) + " is more than " + std::to_string(kMaxFramesPerFile) + " frames in one file";
  DcmElement* pixels = nullptr;
  if (frames == 1 || !has_pixel_data || x.isEncapsulated() || ds->findAndGetElement(DCM_PixelData, pixels).bad() || !pixels) return {};
  const std::uint64_t frame_bytes = std::uint64_t{ushort(ds, DCM_Rows)} * ushort(ds, DCM_Columns) *
                                    std::max(1u, ushort(ds, DCM_SamplesPerPixel, 1)) * std::max(1u, ushort(ds, DCM_BitsAllocated) / 8);
  const std::uint64_t held = frame_bytes == 0 ? 0 : pixels->getLength() / frame_bytes;
  if (held >= static_cast<std::uint64_t>(frames)) return {};
  return "NumberOfFrames " + std::to_string(frames) + ", but the pixel data holds " + std::to_string(held) + " frame(s)";
}

double ms_or_unknown(std::optional<double> ms) { return ms ? units::ms_to_s(*ms) : kUnknown; }
double mm_or_unknown(std::optional<double> mm) { return mm ? units::mm_to_m(*mm) : kUnknown; }

// Functional groups of one frame of an Enhanced MR object: an attribute is
// looked up in the per-frame group, then the shared group, then the top level.
class FrameAttributes {
 public:
  FrameAttributes(DcmDataset* ds, std::size_t frame) : ds_(ds) {
    DcmItem* item = nullptr;
    if (ds->findAndGetSequenceItem(DCM_PerFrameFunctionalGroupsSequence, item, static_cast<int>(frame)).good())
      per_frame_ = item;
    item = nullptr;
    if (ds->findAndGetSequenceItem(DCM_SharedFunctionalGroupsSequence, item, 0).good()) shared_ = item;
  }

  // The item of functional group `sequence` that holds `tag`, or the top-level dataset.
  DcmItem* holder(const DcmTagKey& sequence, const DcmTagKey& tag) const {
    for (DcmItem* groups : {per_frame_, shared_}) {
      DcmItem* item = nullptr;
      if (groups != nullptr && groups->findAndGetSequenceItem(sequence, item, 0).good() && item != nullptr &&
          item->tagExists(tag)) {
        return item;
      }
    }
    return ds_;
  }

 private:
  DcmDataset* ds_;
  DcmItem* per_frame_ = nullptr;
  DcmItem* shared_ = nullptr;
};

DicomMetadata read_metadata(DcmDataset* ds, const FrameAttributes& fa) {
  DicomMetadata m;
  m.modality = text(ds, DCM_Modality);
  m.study_uid = text(ds, DCM_StudyInstanceUID);
  m.series_uid = text(ds, DCM_SeriesInstanceUID);
  m.frame_of_reference_uid = text(ds, DCM_FrameOfReferenceUID);
  m.sop_class_uid = text(ds, DCM_SOPClassUID);
  m.series_description = text(ds, DCM_SeriesDescription);
  m.sequence_name = text(ds, DCM_SequenceName);
  if (m.sequence_name.empty()) m.sequence_name = text(ds, DCM_PulseSequenceName);
  m.manufacturer = text(ds, DCM_Manufacturer);
  m.acquisition_time = text(ds, DCM_AcquisitionTime);
  if (m.acquisition_time.empty()) m.acquisition_time = text(ds, DCM_AcquisitionDateTime);
  m.series_number = integer(ds, DCM_SeriesNumber);
  auto te = number(fa.holder(DCM_MREchoSequence, DCM_EffectiveEchoTime), DCM_EffectiveEchoTime);
  m.echo_time_s = ms_or_unknown(te ? te : number(ds, DCM_EchoTime));
  m.repetition_time_s =
      ms_or_unknown(number(fa.holder(DCM_MRTimingAndRelatedParametersSequence, DCM_RepetitionTime), DCM_RepetitionTime));
  const auto flip = number(fa.holder(DCM_MRTimingAndRelatedParametersSequence, DCM_FlipAngle), DCM_FlipAngle);
  m.flip_angle_rad = flip ? units::deg_to_rad(*flip) : kUnknown;
  const auto bw = number(fa.holder(DCM_MRImagingModifierSequence, DCM_PixelBandwidth), DCM_PixelBandwidth);
  m.pixel_bandwidth_Hz_per_pixel = bw ? *bw : kUnknown;
  const auto b0 = number(ds, DCM_MagneticFieldStrength);
  m.field_strength_T = b0 ? *b0 : kUnknown;
  m.phase_encoding_direction = nested_text(ds, DCM_InPlanePhaseEncodingDirection);
  m.scanning_sequence = nested_text(ds, DCM_ScanningSequence);
  m.echo_pulse_sequence = nested_text(ds, DCM_EchoPulseSequence);
  m.sequence_variant = text(ds, DCM_SequenceVariant);
  m.scan_options = text(ds, DCM_ScanOptions);
  m.echo_train_length = integer(ds, DCM_EchoTrainLength, 0);
  m.acquisition_type = nested_text(ds, DCM_MRAcquisitionType);
  return m;
}

void read_geometry(const FrameAttributes& fa, DicomFrame& f) {
  DcmItem* pos = fa.holder(DCM_PlanePositionSequence, DCM_ImagePositionPatient);
  DcmItem* ori = fa.holder(DCM_PlaneOrientationSequence, DCM_ImageOrientationPatient);
  DcmItem* measures = fa.holder(DCM_PixelMeasuresSequence, DCM_PixelSpacing);
  std::array<std::optional<double>, 3> p;
  std::array<std::optional<double>, 6> o;
  for (unsigned long i = 0; i < 3; ++i) p[i] = number(pos, DCM_ImagePositionPatient, i);
  for (unsigned long i = 0; i < 6; ++i) o[i] = number(ori, DCM_ImageOrientationPatient, i);
  const auto row_spacing = number(measures, DCM_PixelSpacing, 0);
  const auto col_spacing = number(measures, DCM_PixelSpacing, 1);
  f.slice_thickness_m = mm_or_unknown(number(fa.holder(DCM_PixelMeasuresSequence, DCM_SliceThickness), DCM_SliceThickness));
  f.spacing_between_slices_m = mm_or_unknown(
      number(fa.holder(DCM_PixelMeasuresSequence, DCM_SpacingBetweenSlices), DCM_SpacingBetweenSlices));
  const bool complete = std::all_of(p.begin(), p.end(), [](auto& v) { return v.has_value(); }) &&
                        std::all_of(o.begin(), o.end(), [](auto& v) { return v.has_value(); }) && row_spacing &&
                        col_spacing && *row_spacing > 0 && *col_spacing > 0;
  if (!complete) return;
  const Eigen::Vector3d row(*o[0], *o[1], *o[2]), col(*o[3], *o[4], *o[5]);
  if (row.norm() < 0.5 || col.norm() < 0.5 || row.normalized().cross(col.normalized()).norm() < 0.5) return;
  f.position_m = Eigen::Vector3d(*p[0], *p[1], *p[2]) * 1e-3;
  f.row_direction = row.normalized();
  f.column_direction = col.normalized();
  f.row_spacing_m = units::mm_to_m(*row_spacing);
  f.column_spacing_m = units::mm_to_m(*col_spacing);
  f.has_geometry = true;
}

}  // namespace

std::string orientation_name(const DicomFrame& f) {
  if (!f.has_geometry) return "no geometry";
  const Eigen::Vector3d n = f.normal().cwiseAbs();
  Eigen::Index axis = 0;
  const double largest = n.maxCoeff(&axis);
  const char* names[] = {"sagittal", "coronal", "axial"};
  std::string name = largest > 0.99 ? "" : "oblique ";
  name += names[axis];
  return name;
}

DicomFileResult read_dicom_header(const fs::path& file) {
  init_dcmtk_once();
  DicomFileResult result;
  DcmFileFormat ff;
  std::string error;
  switch (load(file, ff, 512, error)) {
    case LoadStatus::kNotDicom:
      result.status = DicomFileResult::Status::kNotDicom;
      return result;
    case LoadStatus::kUnreadable:
      result.status = DicomFileResult::Status::kUnreadable;
      result.reason = error;
      return result;
    case LoadStatus::kOk:
      break;
  }
  DcmDataset* ds = ff.getDataset();
  // Names and descriptions in the file's Specific Character Set (ISO 8859-x,
  // GB18030, ...) as UTF-8. Where that fails (an undeclared or unknown set),
  // text() still keeps every string valid UTF-8.
  if (ds->tagExists(DCM_SpecificCharacterSet)) (void)ds->convertToUTF8();
  const bool has_pixel_data = ds->tagExists(DCM_PixelData);
  if (!has_pixel_data && !ds->tagExists(DCM_Rows)) {
    // A DICOMDIR, structured report or presentation state: DICOM, but no image.
    result.status = DicomFileResult::Status::kNotDicom;
    return result;
  }
  const E_TransferSyntax xfer = ds->getOriginalXfer();
  const DcmXfer x(xfer);
  const int frames = std::max(1, integer(ds, DCM_NumberOfFrames, 1));
  // NumberOfFrames is the file's word: a small file that claims 10^9 frames must not make 10^9
  // records (it ran out of memory). Native pixel data holds rows * columns * samples * bytes a
  // frame; compressed frames are bounded by kMaxFramesPerFile.
  if (const std::string why = implausible_frame_count(ds, x, frames, has_pixel_data); !why.empty()) {
    result.status = DicomFileResult::Status::kUnreadable;
    result.reason = why;
    return result;
  }
  result.status = DicomFileResult::Status::kFrames;
  result.frames.reserve(static_cast<std::size_t>(frames));
  for (int k = 0; k < frames; ++k) {
    const FrameAttributes fa(ds, static_cast<std::size_t>(k));
    DicomFrame f;
    f.file = file;
    f.frame_index = static_cast<std::size_t>(k);
    f.frames_in_file = static_cast<std::size_t>(frames);
    f.meta = read_metadata(ds, fa);
    f.sop_instance_uid = text(ds, DCM_SOPInstanceUID);
    f.image_type = text(fa.holder(DCM_MRImageFrameTypeSequence, DCM_FrameType), DCM_FrameType);
    if (f.image_type.empty()) f.image_type = text(ds, DCM_ImageType);
    f.mosaic = text(ds, DCM_ImageType).find("MOSAIC") != std::string::npos;
    f.transfer_syntax = x.getXferName();
    f.transfer_syntax_uid = x.getXferID();
    f.transfer_syntax_supported = decodable(xfer);
    f.has_pixel_data = has_pixel_data;
    f.echo_number = integer(ds, DCM_EchoNumbers);
    f.acquisition_number = integer(ds, DCM_AcquisitionNumber);
    f.temporal_position = integer(fa.holder(DCM_FrameContentSequence, DCM_TemporalPositionIndex), DCM_TemporalPositionIndex,
                                  integer(ds, DCM_TemporalPositionIdentifier));
    f.instance_number = integer(ds, DCM_InstanceNumber);
    read_geometry(fa, f);
    f.rows = ushort(ds, DCM_Rows);
    f.columns = ushort(ds, DCM_Columns);
    f.bits_allocated = ushort(ds, DCM_BitsAllocated);
    f.bits_stored = ushort(ds, DCM_BitsStored, f.bits_allocated);
    f.pixel_representation = ushort(ds, DCM_PixelRepresentation);
    f.samples_per_pixel = ushort(ds, DCM_SamplesPerPixel, 1);
    f.photometric = text(ds, DCM_PhotometricInterpretation);
    DcmItem* rescale = fa.holder(DCM_PixelValueTransformationSequence, DCM_RescaleSlope);
    f.rescale_slope = number(rescale, DCM_RescaleSlope).value_or(1.0);
    f.rescale_intercept =
        number(fa.holder(DCM_PixelValueTransformationSequence, DCM_RescaleIntercept), DCM_RescaleIntercept).value_or(0.0);
    if (f.rescale_slope == 0.0) f.rescale_slope = 1.0;  // a zero slope is a writer's bug, not a blank image
    result.frames.push_back(std::move(f));
  }
  return result;
}

namespace {

template <typename Raw>
void decode_frame(const Raw* raw, const DicomFrame& f, float* out) {
  const std::size_t n = static_cast<std::size_t>(f.rows) * f.columns;
  const unsigned stored = std::clamp(f.bits_stored, 1u, static_cast<unsigned>(8 * sizeof(Raw)));
  const std::uint32_t mask = stored >= 32 ? 0xffffffffu : ((1u << stored) - 1u);
  const std::uint32_t sign_bit = 1u << (stored - 1);
  const bool is_signed = f.pixel_representation == 1;
  const double slope = f.rescale_slope, intercept = f.rescale_intercept;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t bits = static_cast<std::uint32_t>(raw[i]) & mask;
    // Two's complement of `stored` bits, sign-extended.
    const double v = (is_signed && (bits & sign_bit)) ? static_cast<double>(static_cast<std::int64_t>(bits) - (std::int64_t{1} << stored))
                                                      : static_cast<double>(bits);
    out[i] = static_cast<float>(v * slope + intercept);
  }
}

}  // namespace

void read_dicom_pixels(const fs::path& file, std::span<const FrameDestination> frames) {
  init_dcmtk_once();
  DcmFileFormat ff;
  std::string error;
  if (load(file, ff, DCM_MaxReadLength, error) != LoadStatus::kOk) {
    throw Error(ErrorCode::kDataLoss, file.string() + ": cannot read pixel data (" + error + ")");
  }
  DcmDataset* ds = ff.getDataset();
  if (DcmXfer(ds->getOriginalXfer()).isEncapsulated()) {
    const OFCondition cond = ds->chooseRepresentation(EXS_LittleEndianExplicit, nullptr);
    if (cond.bad() || !ds->canWriteXfer(EXS_LittleEndianExplicit)) {
      throw Error(ErrorCode::kUnavailable, file.string() + ": cannot decode transfer syntax " +
                                               DcmXfer(ds->getOriginalXfer()).getXferName() + " (" + cond.text() + ")");
    }
  }
  DcmElement* element = nullptr;
  if (ds->findAndGetElement(DCM_PixelData, element).bad() || element == nullptr) {
    throw Error(ErrorCode::kDataLoss, file.string() + ": no pixel data");
  }
  for (const FrameDestination& d : frames) {
    const DicomFrame& f = *d.frame;
    const std::size_t n = static_cast<std::size_t>(f.rows) * f.columns;
    const std::size_t bytes_per_pixel = f.bits_allocated / 8;
    const std::size_t needed_bytes = (f.frame_index + 1) * n * bytes_per_pixel;
    if (element->getLength() < needed_bytes) {
      throw Error(ErrorCode::kDataLoss, file.string() + ": pixel data truncated (" + std::to_string(element->getLength()) +
                                            " bytes, frame " + std::to_string(f.frame_index + 1) + " needs " +
                                            std::to_string(needed_bytes) + ")");
    }
    OFCondition cond;
    if (f.bits_allocated == 16) {
      Uint16* raw = nullptr;
      cond = element->getUint16Array(raw);
      if (cond.good() && raw != nullptr) decode_frame(raw + f.frame_index * n, f, d.pixels);
    } else if (f.bits_allocated == 8) {
      Uint8* raw = nullptr;
      cond = element->getUint8Array(raw);
      if (cond.good() && raw != nullptr) decode_frame(raw + f.frame_index * n, f, d.pixels);
    } else {
      throw Error(ErrorCode::kInvalidInput, file.string() + ": BitsAllocated " + std::to_string(f.bits_allocated) +
                                                " unsupported, expected 8 or 16");
    }
    if (cond.bad()) throw Error(ErrorCode::kDataLoss, file.string() + ": pixel data unreadable (" + cond.text() + ")");
  }
}

}  // namespace mrnav::mri
