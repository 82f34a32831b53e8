#include "mri/pulseq_writer.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/staged_output.hpp"
#include "mri/md5.hpp"
#include "mri/pulseq_shape.hpp"

namespace mrnav::mri {
namespace {

std::string num(double v, int digits = 12) {
  if (v == 0.0) return "0";  // also turns -0 into 0
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

// Seconds to microseconds, rounded to 1e-6 us so that 19.999999999 prints as 20.
std::string us(double seconds) { return num(std::round(seconds * 1e12) / 1e6); }

// A library of rows keyed by their text (id excluded): equal events share one id.
class Library {
 public:
  std::size_t find_or_add(const std::string& row) {
    const auto [it, inserted] = ids_.emplace(row, rows_.size() + 1);
    if (inserted) rows_.push_back(row);
    return it->second;
  }
  const std::vector<std::string>& rows() const { return rows_; }

 private:
  std::map<std::string, std::size_t> ids_;
  std::vector<std::string> rows_;
};

class Writer {
 public:
  Writer(const Sequence& s, const PulseqWriteOptions& o) : seq_(s), v15_(o.version_minor == 5) {
    if (o.version_minor != 4 && o.version_minor != 5)
      throw Error(ErrorCode::kInvalidInput, "Pulseq writer: version 1." + std::to_string(o.version_minor) +
                                                " cannot be written (1.4 or 1.5)");
  }
  std::string write();

 private:
  [[noreturn]] void fail(std::size_t block, const std::string& what) const {
    throw Error(ErrorCode::kInvalidInput, "Pulseq writer: block " + std::to_string(block + 1) + ": " + what);
  }

  std::size_t shape(const std::vector<double>& samples, std::size_t block, const char* what) {
    if (samples.empty()) fail(block, std::string(what) + " shape is empty");
    // Blocks hold their own copies of shared shapes: look the samples up before compressing.
    if (const auto it = shape_cache_.find(samples); it != shape_cache_.end()) return it->second;
    const std::size_t id = add_shape(samples);
    shape_cache_.emplace(samples, id);
    return id;
  }

  std::size_t add_shape(const std::vector<double>& samples) {
    const std::vector<double> packed = compress_shape(samples);
    const std::vector<double>& stored = packed.size() < samples.size() ? packed : samples;
    std::string text = "num_samples " + std::to_string(samples.size()) + "\n";
    for (double v : stored) text += num(v, 9) + "\n";
    return shapes_.find_or_add(text);
  }

  std::size_t time_shape(const std::vector<double>& t_s, double raster_s, std::size_t block, const char* what) {
    std::vector<double> units(t_s.size());
    for (std::size_t i = 0; i < t_s.size(); ++i) units[i] = t_s[i] / raster_s;
    return shape(units, block, what);
  }

  std::size_t rf(const RfPulse& p, std::size_t block) {
    if (p.phase_rad.size() != p.magnitude.size() || p.t_s.size() != p.magnitude.size())
      fail(block, "RF magnitude, phase and time have different lengths");
    const double raster = seq_.raster.rf_s;
    if (!p.time_shaped && std::abs(p.raster_s - raster) > 1e-15)
      fail(block, "RF raster " + num(p.raster_s) + " s differs from the sequence's " + num(raster) + " s");
    std::vector<double> phase(p.phase_rad.size());
    for (std::size_t i = 0; i < phase.size(); ++i) phase[i] = p.phase_rad[i] / (2.0 * kPi);
    const std::size_t mag_id = shape(p.magnitude, block, "RF magnitude");
    const std::size_t phase_id = shape(phase, block, "RF phase");
    const std::size_t time_id = p.time_shaped ? time_shape(p.t_s, raster, block, "RF time") : 0;
    std::string row = num(p.amplitude_Hz) + " " + std::to_string(mag_id) + " " + std::to_string(phase_id) + " " +
                      std::to_string(time_id) + " ";
    if (v15_) row += us(p.center_s >= 0.0 ? p.center_s : 0.5 * p.shape_duration_s) + " ";
    row += us(p.delay_s) + " ";
    if (v15_) row += num(p.freq_ppm) + " " + num(p.phase_ppm) + " ";
    row += num(p.freq_offset_Hz) + " " + num(p.phase_offset_rad);
    if (v15_) row += std::string(" ") + p.use;
    return rfs_.find_or_add(row);
  }

  std::size_t gradient(const Gradient& g, std::size_t block) {
    if (g.kind == Gradient::Kind::kTrapezoid) {
      if (g.rise_s < 0 || g.flat_s < 0 || g.fall_s < 0 || g.delay_s < 0) fail(block, "trapezoid with a negative time");
      return grads_.find_or_add("t " + num(g.amplitude_Hz_per_m) + " " + us(g.rise_s) + " " + us(g.flat_s) + " " +
                                us(g.fall_s) + " " + us(g.delay_s));
    }
    if (g.t_s.size() != g.waveform.size()) fail(block, "gradient waveform and time have different lengths");
    const double raster = seq_.raster.gradient_s;
    if (!g.time_shaped && std::abs(g.raster_s - raster) > 1e-15)
      fail(block, "gradient raster " + num(g.raster_s) + " s differs from the sequence's " + num(raster) + " s");
    const std::size_t shape_id = shape(g.waveform, block, "gradient");
    const std::size_t time_id = g.time_shaped ? time_shape(g.t_s, raster, block, "gradient time") : 0;
    std::string row = "g " + num(g.amplitude_Hz_per_m) + " ";
    if (v15_) row += num(g.first * g.amplitude_Hz_per_m) + " " + num(g.last * g.amplitude_Hz_per_m) + " ";
    row += std::to_string(shape_id) + " " + std::to_string(time_id) + " " + us(g.delay_s);
    return grads_.find_or_add(row);
  }

  std::size_t adc(const Adc& a) {
    std::string row = std::to_string(a.num_samples) + " " + num(std::round(a.dwell_s * 1e15) / 1e6) + " " + us(a.delay_s) + " ";
    if (v15_) row += num(a.freq_ppm) + " " + num(a.phase_ppm) + " ";
    row += num(a.freq_offset_Hz) + " " + num(a.phase_offset_rad);
    if (v15_) row += " 0";
    return adcs_.find_or_add(row);
  }

  std::size_t labels(const std::vector<Label>& list) {
    std::size_t next = 0;
    for (const Label& l : list) {
      const bool set = l.op == Label::Op::kSet;
      const std::size_t ref = (set ? label_set_ : label_inc_).find_or_add(std::to_string(l.value) + " " + l.name);
      next = extensions_.find_or_add(std::to_string(set ? 1 : 2) + " " + std::to_string(ref) + " " + std::to_string(next));
    }
    return next;
  }

  const Sequence& seq_;
  bool v15_;
  std::map<std::vector<double>, std::size_t> shape_cache_;
  Library shapes_, rfs_, grads_, adcs_, label_set_, label_inc_, extensions_;
};

std::string Writer::write() {
  std::ostringstream blocks;
  double total = 0.0;
  for (std::size_t b = 0; b < seq_.blocks.size(); ++b) {
    const Block& block = seq_.blocks[b];
    const double units = block.duration_s / seq_.raster.block_s;
    const double rounded = std::round(units);
    if (block.duration_s < 0.0 || std::abs(units - rounded) > 1e-6)
      fail(b, "duration " + num(block.duration_s) + " s is not a multiple of the block raster " + num(seq_.raster.block_s) + " s");
    total += block.duration_s;
    blocks << (b + 1) << " " << static_cast<long long>(rounded) << " " << (block.rf ? rf(*block.rf, b) : 0);
    for (int a = 0; a < 3; ++a) blocks << " " << (block.gradient(a) ? gradient(*block.gradient(a), b) : 0);
    blocks << " " << (block.adc ? adc(*block.adc) : 0) << " " << labels(block.labels) << "\n";
  }

  std::ostringstream out;
  out << "# Pulseq sequence file\n# Created by mrnav\n\n[VERSION]\nmajor 1\nminor " << (v15_ ? 5 : 4)
      << "\nrevision " << (v15_ ? 0 : 2) << "\n\n[DEFINITIONS]\n";
  std::map<std::string, std::string> defs = seq_.definitions;
  defs["AdcRasterTime"] = num(seq_.raster.adc_s);
  defs["BlockDurationRaster"] = num(seq_.raster.block_s);
  defs["GradientRasterTime"] = num(seq_.raster.gradient_s);
  defs["RadiofrequencyRasterTime"] = num(seq_.raster.rf_s);
  defs["TotalDuration"] = num(total);
  for (const auto& [key, value] : defs) {
    if (key.empty() || key.find_first_of(" \t\n#") != std::string::npos || value.find_first_of("\n#") != std::string::npos)
      throw Error(ErrorCode::kInvalidInput, "Pulseq writer: definition \"" + key + "\" cannot be written");
    out << key << " " << value << "\n";
  }
  out << "\n# Format of blocks:\n# NUM DUR RF  GX  GY  GZ  ADC  EXT\n[BLOCKS]\n" << blocks.str();

  auto table = [&](const char* header, const char* format, const Library& lib, char kind = 0) {
    bool any = false;
    for (std::size_t i = 0; i < lib.rows().size(); ++i) {
      const std::string& row = lib.rows()[i];
      if (kind && row[0] != kind) continue;
      if (!any) out << "\n" << format << header << "\n";
      any = true;
      out << (i + 1) << " " << (kind ? row.substr(2) : row) << "\n";
    }
  };
  table("[RF]",
        v15_ ? "# Format of RF events:\n# id amplitude mag_id phase_id time_shape_id center delay freqPPM phasePPM freq phase use\n"
               "# ..        Hz      ..       ..            ..     us    us     ppm  rad/MHz   Hz   rad  ..\n"
             : "# Format of RF events:\n# id amplitude mag_id phase_id time_shape_id delay freq phase\n"
               "# ..        Hz      ..       ..            ..    us   Hz   rad\n",
        rfs_);
  table("[GRADIENTS]",
        v15_ ? "# Format of arbitrary gradients:\n#   time_shape_id of 0 means default timing (stepping with grad_raster starting at 1/2 of grad_raster)\n"
               "# id amplitude first last amp_shape_id time_shape_id delay\n# ..      Hz/m  Hz/m Hz/m           ..            ..    us\n"
             : "# Format of arbitrary gradients:\n#   time_shape_id of 0 means default timing (stepping with grad_raster starting at 1/2 of grad_raster)\n"
               "# id amplitude amp_shape_id time_shape_id delay\n# ..      Hz/m           ..            ..    us\n",
        grads_, 'g');
  table("[TRAP]", "# Format of trapezoid gradients:\n# id amplitude rise flat fall delay\n# ..      Hz/m   us   us   us    us\n",
        grads_, 't');
  table("[ADC]",
        v15_ ? "# Format of ADC events:\n# id num dwell delay freqPPM phasePPM freq phase phase_id\n# ..  ..    ns    us     ppm  rad/MHz   Hz   rad       ..\n"
             : "# Format of ADC events:\n# id num dwell delay freq phase\n# ..  ..    ns    us   Hz   rad\n",
        adcs_);
  if (!extensions_.rows().empty()) {
    table("[EXTENSIONS]", "# Format of extension lists:\n# id type ref next_id\n# next_id of 0 terminates the list\n", extensions_);
    if (!label_set_.rows().empty()) table("extension LABELSET 1", "# id set labelstring\n", label_set_);
    if (!label_inc_.rows().empty()) table("extension LABELINC 2", "# id inc labelstring\n", label_inc_);
  }
  if (!shapes_.rows().empty()) {
    out << "\n# Sequence Shapes\n[SHAPES]\n";
    for (std::size_t i = 0; i < shapes_.rows().size(); ++i) out << "\nshape_id " << (i + 1) << "\n" << shapes_.rows()[i];
  }
  std::string body = out.str();
  // The hash covers everything before the newline that precedes [SIGNATURE].
  const std::string hash = md5_hex(body);
  body += "\n[SIGNATURE]\n# This is the hash of the Pulseq file, calculated right before the [SIGNATURE] section was added\n"
          "# It can be reproduced/verified with md5sum if the file trimmed to the position right above [SIGNATURE]\n"
          "# The new line character preceding [SIGNATURE] BELONGS to the signature (and needs to be stripped away for "
          "recalculating/verification)\nType md5\nHash " + hash + "\n";
  return body;
}

}  // namespace

std::string write_pulseq_text(const Sequence& sequence, const PulseqWriteOptions& options) {
  return Writer(sequence, options).write();
}

void write_pulseq(const Sequence& sequence, const std::filesystem::path& file, const PulseqWriteOptions& options) {
  const std::string text = write_pulseq_text(sequence, options);
  StagedPath staged(file, StagedPath::Kind::kFile);
  {
    std::ofstream out(staged.staging(), std::ios::binary);
    out << text;
    out.close();
    if (!out) throw Error(ErrorCode::kUnavailable, file.string() + ": cannot be written");
  }
  staged.commit();
}

}  // namespace mrnav::mri
