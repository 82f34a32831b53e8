#include "mri/dicom_series.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "core/single_line.hpp"
#include "core/log.hpp"
#include "core/parallel.hpp"
#include "core/progress.hpp"
#include "core/units.hpp"

namespace mrnav::mri {
namespace fs = std::filesystem;

namespace {

// DS strings carry positions rounded to 1e-4..1e-2 mm; two slices closer than
// this are at the same place, and gaps that differ by less are equal.
constexpr double kPositionTolerance_m = 2e-5;
// Gaps may also differ by this fraction of the gap (writers round to ~3 digits).
constexpr double kRelativeGapTolerance = 0.01;
// Direction cosines that differ by less are the same orientation (~0.06 deg).
constexpr double kOrientationTolerance = 1e-3;

std::vector<fs::path> collect_files(std::span<const fs::path> inputs) {
  std::vector<fs::path> files;
  for (const fs::path& input : inputs) {
    std::error_code ec;
    if (fs::is_directory(input, ec)) {
      for (auto it = fs::recursive_directory_iterator(input, fs::directory_options::skip_permission_denied, ec);
           it != fs::recursive_directory_iterator(); it.increment(ec)) {
        if (ec) break;
        if (it->is_regular_file(ec)) files.push_back(it->path());
      }
      // A walk that stopped early would drop slices silently: say so instead.
      if (ec) throw Error(ErrorCode::kInvalidInput, input.string() + ": cannot list folder (" + ec.message() + ")");
    } else if (fs::exists(input, ec)) {
      files.push_back(input);
    } else {
      throw Error(ErrorCode::kNotFound, input.string() + ": no such file or folder");
    }
  }
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
  return files;
}

std::string mm(double m) {
  std::ostringstream s;
  s.precision(6);
  s << units::m_to_mm(m);
  return s.str();
}

std::string ms(double s) {
  std::ostringstream out;
  out.precision(6);
  out << units::s_to_ms(s);
  return out.str();
}

// "a, b, c and 4 more": the files a message is about.
std::string file_list(const std::vector<const DicomFrame*>& frames) {
  std::vector<std::string> names;
  for (const DicomFrame* f : frames) {
    std::string n = f->file.string();
    if (f->frames_in_file > 1) n += " frame " + std::to_string(f->frame_index + 1);
    if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  }
  std::string out;
  const std::size_t shown = std::min<std::size_t>(names.size(), 4);
  for (std::size_t i = 0; i < shown; ++i) out += (i ? ", " : "") + names[i];
  if (names.size() > shown) out += " and " + std::to_string(names.size() - shown) + " more";
  return out;
}

std::vector<const DicomFrame*> pointers(const std::vector<DicomFrame>& frames) {
  std::vector<const DicomFrame*> p;
  for (const auto& f : frames) p.push_back(&f);
  return p;
}

struct Group {
  std::string label;
  std::vector<DicomFrame> frames;
  std::vector<std::string> problems;
};

void append_label(std::string& label, const std::string& part) { label += (label.empty() ? "" : ", ") + part; }

// Splits every group by key(frame) when a group holds more than one key.
template <typename Key, typename LabelOf>
std::vector<Group> split_by(std::vector<Group> groups, Key key, LabelOf label_of) {
  std::vector<Group> out;
  for (Group& g : groups) {
    std::map<decltype(key(g.frames.front())), Group> parts;
    for (DicomFrame& f : g.frames) {
      Group& part = parts[key(f)];
      if (part.frames.empty()) {
        part.label = g.label;
        part.problems = g.problems;
        append_label(part.label, label_of(f));
      }
      part.frames.push_back(std::move(f));
    }
    if (parts.size() == 1) {
      g.frames = std::move(parts.begin()->second.frames);
      out.push_back(std::move(g));
    } else {
      for (auto& [k, part] : parts) out.push_back(std::move(part));
    }
  }
  return out;
}

bool same_orientation(const DicomFrame& a, const DicomFrame& b) {
  if (a.has_geometry != b.has_geometry) return false;
  if (!a.has_geometry) return true;
  return (a.row_direction - b.row_direction).cwiseAbs().maxCoeff() < kOrientationTolerance &&
         (a.column_direction - b.column_direction).cwiseAbs().maxCoeff() < kOrientationTolerance;
}

// Orientation clusters of a group: index of the cluster of each frame.
std::vector<int> orientation_clusters(const std::vector<DicomFrame>& frames, int& count) {
  std::vector<const DicomFrame*> representatives;
  std::vector<int> cluster(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    int c = -1;
    for (std::size_t r = 0; r < representatives.size() && c < 0; ++r) {
      if (same_orientation(*representatives[r], frames[i])) c = static_cast<int>(r);
    }
    if (c < 0) {
      c = static_cast<int>(representatives.size());
      representatives.push_back(&frames[i]);
    }
    cluster[i] = c;
  }
  count = static_cast<int>(representatives.size());
  return cluster;
}

std::vector<Group> split_orientations(std::vector<Group> groups, bool split) {
  std::vector<Group> out;
  for (Group& g : groups) {
    int count = 0;
    const std::vector<int> cluster = orientation_clusters(g.frames, count);
    if (count == 1) {
      out.push_back(std::move(g));
      continue;
    }
    std::vector<Group> parts(static_cast<std::size_t>(count));
    for (std::size_t i = 0; i < g.frames.size(); ++i) parts[static_cast<std::size_t>(cluster[i])].frames.push_back(g.frames[i]);
    if (split) {
      for (int c = 0; c < count; ++c) {
        Group& part = parts[static_cast<std::size_t>(c)];
        part.label = g.label;
        part.problems = g.problems;
        append_label(part.label, "orientation " + std::to_string(c + 1) + " " + orientation_name(part.frames.front()));
        out.push_back(std::move(part));
      }
    } else {
      std::string what = std::to_string(count) + " orientations in one series (";
      for (int c = 0; c < count; ++c) {
        const Group& part = parts[static_cast<std::size_t>(c)];
        what += (c ? "; " : "") + orientation_name(part.frames.front()) + ": " + file_list(pointers(part.frames));
      }
      what += "); slices of different planes cannot stack into one volume (--split-orientations reads each plane)";
      g.problems.push_back(what);
      out.push_back(std::move(g));
    }
  }
  return out;
}

double position_along(const DicomFrame& f, const Eigen::Vector3d& normal) { return f.position_m.dot(normal); }

// Frames at the same position: split by time point, then acquisition, when
// that gives parts without repeats; otherwise the repeats stay (a problem).
std::vector<Group> split_repeated_positions(std::vector<Group> groups) {
  auto has_repeats = [](const Group& g) {
    if (g.frames.empty() || !g.frames.front().has_geometry) return false;
    const Eigen::Vector3d n = g.frames.front().normal();
    std::vector<double> s;
    for (const auto& f : g.frames) s.push_back(position_along(f, n));
    std::sort(s.begin(), s.end());
    for (std::size_t i = 1; i < s.size(); ++i)
      if (s[i] - s[i - 1] < kPositionTolerance_m) return true;
    return false;
  };
  std::vector<Group> out;
  for (Group& g : groups) {
    if (!has_repeats(g)) {
      out.push_back(std::move(g));
      continue;
    }
    bool resolved = false;
    for (int attempt = 0; attempt < 2 && !resolved; ++attempt) {
      std::vector<Group> parts =
          attempt == 0 ? split_by({g}, [](const DicomFrame& f) { return f.temporal_position; },
                                  [](const DicomFrame& f) { return "time point " + std::to_string(f.temporal_position); })
                       : split_by({g}, [](const DicomFrame& f) { return f.acquisition_number; },
                                  [](const DicomFrame& f) { return "acquisition " + std::to_string(f.acquisition_number); });
      if (parts.size() > 1 && std::none_of(parts.begin(), parts.end(), has_repeats)) {
        for (auto& p : parts) out.push_back(std::move(p));
        resolved = true;
      }
    }
    if (!resolved) out.push_back(std::move(g));
  }
  return out;
}

// Checks that do not depend on geometry: codec, mosaic, pixel format, matrix.
void check_pixels(const std::vector<DicomFrame>& frames, std::vector<std::string>& problems) {
  std::map<std::string, std::vector<const DicomFrame*>> unsupported, sizes, spacings;
  std::vector<const DicomFrame*> mosaic, colour, depth, no_pixels;
  for (const DicomFrame& f : frames) {
    if (!f.has_pixel_data) no_pixels.push_back(&f);
    if (!f.transfer_syntax_supported) unsupported[f.transfer_syntax + " (" + f.transfer_syntax_uid + ")"].push_back(&f);
    if (f.mosaic) mosaic.push_back(&f);
    if (f.samples_per_pixel != 1 || f.photometric.rfind("MONOCHROME", 0) != 0) colour.push_back(&f);
    if (f.bits_allocated != 8 && f.bits_allocated != 16) depth.push_back(&f);
    sizes[std::to_string(f.columns) + "x" + std::to_string(f.rows)].push_back(&f);
    if (f.has_geometry) spacings[mm(f.column_spacing_m) + "x" + mm(f.row_spacing_m) + " mm"].push_back(&f);
  }
  for (const auto& [name, fs_] : unsupported) {
    problems.push_back("unsupported transfer syntax " + name + ": no decoder for it in this DCMTK build (" + file_list(fs_) + ")");
  }
  if (!no_pixels.empty()) problems.push_back("no PixelData: an image header without pixels (" + file_list(no_pixels) + ")");
  if (!mosaic.empty()) {
    problems.push_back("Siemens MOSAIC: several slices are tiled in one frame and ImagePositionPatient refers to the "
                       "mosaic, not to a slice; mosaic unpacking is not supported (" + file_list(mosaic) + ")");
  }
  if (!colour.empty()) {
    problems.push_back("not a greyscale image (PhotometricInterpretation " + colour.front()->photometric + ", " +
                       std::to_string(colour.front()->samples_per_pixel) + " samples per pixel) in " + file_list(colour));
  }
  if (!depth.empty()) {
    problems.push_back("BitsAllocated " + std::to_string(depth.front()->bits_allocated) +
                       " unsupported, expected 8 or 16 (" + file_list(depth) + ")");
  }
  auto inconsistent = [&](const char* what, const std::map<std::string, std::vector<const DicomFrame*>>& by) {
    if (by.size() <= 1) return;
    std::string msg = std::string("inconsistent ") + what + ": ";
    bool first = true;
    for (const auto& [value, fs_] : by) {
      msg += (first ? "" : "; ") + value + " in " + file_list(fs_);
      first = false;
    }
    problems.push_back(msg);
  };
  inconsistent("matrix sizes", sizes);
  inconsistent("pixel spacings", spacings);
}

// Sorts frames along the normal and derives the grid from their positions.
void build_geometry(DicomSeries& s, const DicomReadOptions& options) {
  const DicomFrame& first = s.frames.front();
  VolumeGeometry& g = s.geometry;
  g.dims = {first.columns, first.rows, s.frames.size()};
  if (!first.has_geometry) {
    s.problems.push_back("no patient geometry: ImagePositionPatient, ImageOrientationPatient or PixelSpacing missing (" +
                         file_list(pointers(s.frames)) + ")");
    return;
  }
  const Eigen::Vector3d normal = first.normal().normalized();
  std::stable_sort(s.frames.begin(), s.frames.end(), [&](const DicomFrame& a, const DicomFrame& b) {
    return position_along(a, normal) < position_along(b, normal);
  });
  s.positions_m.clear();
  for (const auto& f : s.frames) s.positions_m.push_back(position_along(f, normal));

  g.origin_m = s.frames.front().position_m;
  g.direction.col(0) = first.row_direction;
  g.direction.col(1) = first.column_direction;
  g.direction.col(2) = normal;
  g.spacing_m = Eigen::Vector3d(first.column_spacing_m, first.row_spacing_m, 0.0);
  const std::size_t n = s.frames.size();
  if (n == 1) {
    const double thickness = std::isfinite(first.spacing_between_slices_m) && first.spacing_between_slices_m > 0
                                 ? first.spacing_between_slices_m
                                 : first.slice_thickness_m;
    g.spacing_m[2] = std::isfinite(thickness) && thickness > 0 ? thickness : 1e-3;
    s.notes.push_back("single slice: slice spacing " + mm(g.spacing_m[2]) + " mm taken from " +
                      (std::isfinite(thickness) && thickness > 0 ? "SpacingBetweenSlices/SliceThickness" : "a 1 mm default"));
    return;
  }

  std::vector<double> gaps;
  std::string listed;
  for (std::size_t k = 0; k < n; ++k) {
    listed += (k ? ", " : "") + mm(s.positions_m[k]);
    if (k + 1 < n) gaps.push_back(s.positions_m[k + 1] - s.positions_m[k]);
  }
  std::vector<const DicomFrame*> duplicates;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    if (gaps[k] < kPositionTolerance_m) {
      duplicates.push_back(&s.frames[k]);
      duplicates.push_back(&s.frames[k + 1]);
    }
  }
  if (!duplicates.empty()) {
    const bool same_instance = !duplicates[0]->sop_instance_uid.empty() &&
                               std::all_of(duplicates.begin(), duplicates.end(), [&](const DicomFrame* f) {
                                 return f->sop_instance_uid == duplicates[0]->sop_instance_uid;
                               });
    s.problems.push_back(std::string(same_instance ? "the same instance (SOPInstanceUID " + duplicates[0]->sop_instance_uid +
                                                         ") stored in several files"
                                                   : "duplicate slice positions") +
                         " (positions along the normal, mm: " + listed + "): " + file_list(duplicates));
    return;
  }
  const double min_gap = *std::min_element(gaps.begin(), gaps.end());
  const double max_gap = *std::max_element(gaps.begin(), gaps.end());
  const bool uneven = max_gap - min_gap > std::max(kPositionTolerance_m, kRelativeGapTolerance * min_gap);
  std::size_t nz = n;
  if (uneven) {
    std::string gap_list;
    if (n <= 12) {
      for (std::size_t k = 0; k < gaps.size(); ++k) gap_list += (k ? ", " : "") + mm(gaps[k]);
    } else {  // long stacks: name only the gaps that differ from the smallest
      listed = std::to_string(n) + " slices from " + mm(s.positions_m.front()) + " to " + mm(s.positions_m.back());
      gap_list = mm(min_gap) + " except";
      for (std::size_t k = 0; k < gaps.size(); ++k) {
        if (gaps[k] - min_gap > std::max(kPositionTolerance_m, kRelativeGapTolerance * min_gap)) {
          gap_list += " " + mm(gaps[k]) + " between " + mm(s.positions_m[k]) + " and " + mm(s.positions_m[k + 1]) + ";";
        }
      }
      gap_list.pop_back();
    }
    if (!options.allow_gaps) {
      s.problems.push_back("missing slices or uneven gaps: positions along the normal " + listed + " mm (gaps " + gap_list +
                           " mm); --allow-gaps resamples onto a regular grid");
      return;
    }
    const double span = s.positions_m.back() - s.positions_m.front();
    nz = static_cast<std::size_t>(std::llround(span / min_gap)) + 1;
    s.resampled = true;  // even when nz == n: the frames do not lie on the grid
    s.notes.push_back("resampled " + std::to_string(n) + " slices at " + listed + " mm (gaps " + gap_list + " mm) onto " +
                      std::to_string(nz) + " slices " + mm(span / static_cast<double>(nz - 1)) +
                      " mm apart, linearly interpolated along the normal");
  }
  // The third axis follows the slice positions: for a sheared stack (gantry
  // tilt) it is not the normal, and a normal-based grid would be wrong.
  const Eigen::Vector3d step = (s.frames.back().position_m - s.frames.front().position_m) / static_cast<double>(nz - 1);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d expected = s.frames.front().position_m + step * ((s.positions_m[k] - s.positions_m.front()) / step.dot(normal));
    if ((s.frames[k].position_m - expected).norm() > std::max(kPositionTolerance_m, kRelativeGapTolerance * step.norm())) {
      s.problems.push_back("slice positions do not lie on one line: " + s.frames[k].file.string() + " is " +
                           mm((s.frames[k].position_m - expected).norm()) + " mm off the stack axis");
      return;
    }
  }
  g.dims[2] = nz;
  g.spacing_m[2] = step.norm();
  g.direction.col(2) = step.normalized();
  const double tilt = std::acos(std::clamp(step.normalized().dot(normal), -1.0, 1.0));
  if (tilt > kOrientationTolerance) {
    s.notes.push_back("sheared stack (gantry tilt " + std::to_string(units::rad_to_deg(tilt)) +
                      " deg): the third voxel axis follows the slice positions");
  }
}

DicomSeries finalize(Group group, const DicomReadOptions& options) {
  DicomSeries s;
  s.frames = std::move(group.frames);
  s.label = std::move(group.label);
  s.problems = std::move(group.problems);
  s.meta = s.frames.front().meta;
  s.uid = s.meta.series_uid;
  std::set<fs::path> files;
  for (const auto& f : s.frames) files.insert(f.file);
  s.file_count = files.size();
  check_pixels(s.frames, s.problems);
  int orientations = 0;
  orientation_clusters(s.frames, orientations);
  if (orientations == 1) {
    build_geometry(s, options);
  } else {
    // Mixed planes: no grid exists; show the first frame's plane, zero slice spacing.
    const DicomFrame& f = s.frames.front();
    s.geometry.dims = {f.columns, f.rows, s.frames.size()};
    s.geometry.origin_m = f.position_m;
    s.geometry.direction << f.row_direction, f.column_direction, f.normal();
    s.geometry.spacing_m = Eigen::Vector3d(f.column_spacing_m, f.row_spacing_m, 0.0);
  }
  return s;
}

}  // namespace

DicomScan scan_dicom(std::span<const fs::path> inputs, const DicomReadOptions& options) {
  const std::vector<fs::path> files = collect_files(inputs);
  std::vector<DicomFileResult> results(files.size());
  {
    Progress progress("reading DICOM headers", files.size());
    parallel_for(files.size(), worker_threads(options.threads, files.size()), [&](std::size_t i) {
      results[i] = read_dicom_header(files[i]);
      progress.advance();
    });
  }
  DicomScan scan;
  scan.files_seen = files.size();
  std::map<std::string, Group> by_uid;  // ordered for deterministic output
  for (std::size_t i = 0; i < files.size(); ++i) {
    DicomFileResult& r = results[i];
    if (r.status == DicomFileResult::Status::kNotDicom) {
      ++scan.non_dicom_files;
    } else if (r.status == DicomFileResult::Status::kUnreadable) {
      scan.skipped.push_back(files[i].string() + ": " + r.reason);
      log::warning("skipping ", files[i].string(), ": ", r.reason);
    } else {
      for (DicomFrame& f : r.frames) by_uid[f.meta.series_uid].frames.push_back(std::move(f));
    }
  }
  for (auto& [uid, group] : by_uid) {
    std::vector<Group> groups{std::move(group)};
    groups = split_by(std::move(groups), [](const DicomFrame& f) { return f.image_type; },
                      [](const DicomFrame& f) { return "image type " + f.image_type; });
    groups = split_by(
        std::move(groups),
        [](const DicomFrame& f) {
          const long long te_us = std::isfinite(f.meta.echo_time_s) ? std::llround(f.meta.echo_time_s * 1e6) : -1;
          return std::pair(te_us, f.echo_number);
        },
        [](const DicomFrame& f) {
          return "echo " + std::to_string(f.echo_number) +
                 (std::isfinite(f.meta.echo_time_s) ? ", TE " + ms(f.meta.echo_time_s) + " ms" : "");
        });
    groups = split_orientations(std::move(groups), options.split_orientations);
    groups = split_repeated_positions(std::move(groups));
    for (Group& g : groups) scan.series.push_back(finalize(std::move(g), options));
  }
  std::stable_sort(scan.series.begin(), scan.series.end(), [](const DicomSeries& a, const DicomSeries& b) {
    return std::tie(a.meta.series_number, a.uid) < std::tie(b.meta.series_number, b.uid);
  });
  return scan;
}

DicomScan scan_dicom(const fs::path& input, const DicomReadOptions& options) {
  return scan_dicom(std::span<const fs::path>(&input, 1), options);
}

Volume<float> read_volume(const DicomSeries& series, const DicomReadOptions& options) {
  if (!series.readable()) {
    std::string msg = "series " + series.name() + " refused:";
    for (const auto& p : series.problems) msg += " " + p + ";";
    msg.pop_back();
    throw Error(ErrorCode::kInvalidInput, single_line(msg));  // the problems quote the files' own values
  }
  Volume<float> volume(series.geometry);
  const std::size_t slice_voxels = series.geometry.dims[0] * series.geometry.dims[1];
  const bool regular = !series.resampled;
  std::vector<std::vector<float>> decoded(regular ? 0 : series.frames.size());

  // One load per file, however many of its frames this series uses.
  std::map<fs::path, std::vector<FrameDestination>> by_file;
  for (std::size_t k = 0; k < series.frames.size(); ++k) {
    float* dest = regular ? volume.slice_data(k) : (decoded[k].resize(slice_voxels), decoded[k].data());
    by_file[series.frames[k].file].push_back({&series.frames[k], dest});
  }
  std::vector<const std::pair<const fs::path, std::vector<FrameDestination>>*> jobs;
  for (const auto& entry : by_file) jobs.push_back(&entry);
  {
    Progress progress("reading DICOM pixels", jobs.size());
    parallel_for(jobs.size(), worker_threads(options.threads, jobs.size()), [&](std::size_t i) {
      read_dicom_pixels(jobs[i]->first, jobs[i]->second);
      progress.advance();
    });
  }
  if (regular) return volume;

  // Resample along the normal: grid slice k lies between input slices j, j+1.
  const auto& s = series.positions_m;
  const std::size_t nz = series.geometry.dims[2];
  std::size_t j = 0;
  for (std::size_t k = 0; k < nz; ++k) {
    const double at = s.front() + (s.back() - s.front()) * static_cast<double>(k) / static_cast<double>(nz - 1);
    while (j + 2 < s.size() && s[j + 1] < at) ++j;
    const double w = std::clamp((at - s[j]) / (s[j + 1] - s[j]), 0.0, 1.0);
    float* out = volume.slice_data(k);
    const float* a = decoded[j].data();
    const float* b = decoded[j + 1].data();
    for (std::size_t v = 0; v < slice_voxels; ++v) out[v] = static_cast<float>((1.0 - w) * a[v] + w * b[v]);
  }
  return volume;
}

const DicomSeries& single_series(const DicomScan& scan, const fs::path& path, const std::string& series_uid) {
  std::vector<const DicomSeries*> readable;
  std::string found;
  for (const auto& s : scan.series) {
    if (!series_uid.empty() && s.uid != series_uid && s.name() != series_uid) continue;
    if (s.readable()) readable.push_back(&s);
    found += (found.empty() ? "" : "; ") + s.name() + (s.readable() ? "" : " (refused: " + s.problems.front() + ")");
  }
  if (readable.size() != 1) {
    std::string all;
    if (found.empty())
      for (const auto& s : scan.series) all += (all.empty() ? "" : "; ") + s.name();
    throw Error(ErrorCode::kInvalidInput,
                single_line(path.string() + ": expected exactly one readable series" + (series_uid.empty() ? "" : " " + series_uid) +
                            ", found " + std::to_string(readable.size()) + (found.empty() ? "" : " among: " + found) +
                            (all.empty() ? "" : "; the series there: " + all) + (readable.size() > 1 ? "; name one with --series UID" : "")));
  }
  return *readable.front();
}

Volume<float> read_single_volume(const fs::path& path, const DicomReadOptions& options) {
  return read_volume(single_series(scan_dicom(path, options), path), options);
}

}  // namespace mrnav::mri
