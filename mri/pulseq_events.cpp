// The Pulseq reader's event tables: [RF], [GRADIENTS], [TRAP], [ADC], the
// legacy [DELAYS], and the extension tables with the lists blocks point into.

#include <algorithm>
#include <cctype>

#include "core/constants.hpp"
#include "mri/internal/pulseq_parser.hpp"

namespace mrnav::mri::detail {
namespace {

double rf_center_from_shape(const RfPulse& rf) {
  // As the Pulseq toolboxes do: the middle of the samples within 1e-5 of the peak magnitude.
  double peak = 0.0;
  for (double m : rf.magnitude) peak = std::max(peak, std::abs(m));
  std::size_t first = 0, last = 0;
  bool found = false;
  for (std::size_t i = 0; i < rf.magnitude.size(); ++i)
    if (std::abs(rf.magnitude[i]) >= peak * 0.99999) {
      if (!found) first = i;
      last = i;
      found = true;
    }
  return found ? 0.5 * (rf.t_s[first] + rf.t_s[last]) : 0.0;
}

}  // namespace

Parser::SampleTimes Parser::sample_times(long long time_id, std::size_t samples, double raster_s, const Line& l, const char* event,
                                         const char* samples_name) const {
  const std::string e(event);
  if (time_id < 0) fail(l.number, e + " time shape id " + std::to_string(time_id) + " (oversampled timing) is not supported");
  SampleTimes out;
  if (time_id == 0) {
    out.t_s.resize(samples);
    for (std::size_t i = 0; i < samples; ++i) out.t_s[i] = (static_cast<double>(i) + 0.5) * raster_s;
    out.shape_duration_s = static_cast<double>(samples) * raster_s;
    return out;
  }
  const std::vector<double>& t = shape(static_cast<std::size_t>(time_id), l, (e + " time").c_str());
  if (t.size() != samples)
    fail(l.number, e + " time shape has " + std::to_string(t.size()) + " samples, " + samples_name + " shape " + std::to_string(samples));
  for (std::size_t i = 1; i < t.size(); ++i)
    if (t[i] < t[i - 1]) fail(l.number, e + " time shape " + std::to_string(time_id) + " is not increasing");
  out.t_s.resize(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) out.t_s[i] = t[i] * raster_s;
  out.shape_duration_s = out.t_s.back();
  out.time_shaped = true;
  return out;
}

void Parser::read_rf(const Section& s) {
  for (const Line& l : s.lines) {
    const std::size_t cols = legacy() ? 7 : v15() ? 12 : 8;
    expect_columns(l, {cols}, "[RF]");
    const std::size_t key = id(l, 0, "RF id");
    check_new_id(rfs_, key, l, "RF");
    RfPulse rf;
    std::size_t c = 1;
    rf.amplitude_Hz = number(l, c++, "RF amplitude");
    const std::size_t mag_id = id(l, c++, "RF magnitude shape id");
    const std::size_t phase_id = id(l, c++, "RF phase shape id");
    long long time_id = legacy() ? 0 : integer(l, c++, "RF time shape id");
    if (v15()) {
      rf.center_s = number(l, c++, "RF center") * 1e-6;
    }
    rf.delay_s = number(l, c++, "RF delay") * 1e-6;
    if (v15()) {
      rf.freq_ppm = number(l, c++, "RF freq_ppm");
      rf.phase_ppm = number(l, c++, "RF phase_ppm");
    }
    rf.freq_offset_Hz = number(l, c++, "RF frequency offset");
    rf.phase_offset_rad = number(l, c++, "RF phase offset");
    if (v15()) {
      const std::string_view use = l.tokens[c++];
      if (use.size() != 1 || std::string_view("erispu").find(use[0]) == std::string_view::npos)
        fail(l.number, "RF use \"" + std::string(use) + "\" is not one of e r i s p u");
      rf.use = use[0];
    }
    if (rf.delay_s < 0.0) fail(l.number, "RF delay is negative");
    rf.magnitude = shape(mag_id, l, "RF magnitude");
    if (phase_id == 0) fail(l.number, "RF phase shape id 0: a phase shape is required");
    const std::vector<double>& phase = shape(phase_id, l, "RF phase");
    if (phase.size() != rf.magnitude.size())
      fail(l.number, "RF phase shape has " + std::to_string(phase.size()) + " samples, magnitude shape " +
                         std::to_string(rf.magnitude.size()));
    std::vector<double> phase_rad(phase.size());
    for (std::size_t i = 0; i < phase.size(); ++i) phase_rad[i] = 2.0 * kPi * phase[i];
    rf.phase_rad = std::move(phase_rad);
    rf.raster_s = seq_.raster.rf_s;
    SampleTimes times = sample_times(time_id, rf.magnitude.size(), rf.raster_s, l, "RF", "magnitude");
    rf.t_s = std::move(times.t_s);
    rf.shape_duration_s = times.shape_duration_s;
    rf.time_shaped = times.time_shaped;
    if (rf.center_s < 0.0) rf.center_s = rf_center_from_shape(rf);
    rfs_[key] = {std::move(rf), l.number};
  }
}

void Parser::read_gradients(const Section& s) {
  for (const Line& l : s.lines) {
    const std::size_t cols = legacy() ? 4 : v15() ? 7 : 5;
    expect_columns(l, {cols}, "[GRADIENTS]");
    const std::size_t key = id(l, 0, "gradient id");
    check_new_id(grads_, key, l, "gradient");
    Gradient g;
    g.kind = Gradient::Kind::kArbitrary;
    std::size_t c = 1;
    g.amplitude_Hz_per_m = number(l, c++, "gradient amplitude");
    double first_Hz = 0.0, last_Hz = 0.0;
    if (v15()) {
      first_Hz = number(l, c++, "gradient first");
      last_Hz = number(l, c++, "gradient last");
    }
    const std::size_t shape_id = id(l, c++, "gradient shape id");
    const long long time_id = legacy() ? 0 : integer(l, c++, "gradient time shape id");
    g.delay_s = number(l, c++, "gradient delay") * 1e-6;
    if (g.delay_s < 0.0) fail(l.number, "gradient delay is negative");
    g.waveform = shape(shape_id, l, "gradient");
    g.raster_s = seq_.raster.gradient_s;
    SampleTimes times = sample_times(time_id, g.waveform.size(), g.raster_s, l, "gradient", "amplitude");
    g.t_s = std::move(times.t_s);
    g.shape_duration_s = times.shape_duration_s;
    g.time_shaped = times.time_shaped;
    if (v15()) {
      const double a = g.amplitude_Hz_per_m;
      g.first = a != 0.0 ? first_Hz / a : 0.0;
      g.last = a != 0.0 ? last_Hz / a : 0.0;
    }
    grad_has_first_last_[key] = v15();
    grads_[key] = {std::move(g), l.number};
  }
}

void Parser::read_trapezoids(const Section& s) {
  for (const Line& l : s.lines) {
    expect_columns(l, {6}, "[TRAP]");
    const std::size_t key = id(l, 0, "trapezoid id");
    check_new_id(grads_, key, l, "gradient");
    Gradient g;
    g.kind = Gradient::Kind::kTrapezoid;
    g.amplitude_Hz_per_m = number(l, 1, "trapezoid amplitude");
    g.rise_s = number(l, 2, "trapezoid rise") * 1e-6;
    g.flat_s = number(l, 3, "trapezoid flat") * 1e-6;
    g.fall_s = number(l, 4, "trapezoid fall") * 1e-6;
    g.delay_s = number(l, 5, "trapezoid delay") * 1e-6;
    g.raster_s = seq_.raster.gradient_s;
    if (g.rise_s < 0.0 || g.flat_s < 0.0 || g.fall_s < 0.0 || g.delay_s < 0.0) fail(l.number, "trapezoid times must not be negative");
    grads_[key] = {std::move(g), l.number};
  }
}

void Parser::read_adcs(const Section& s) {
  for (const Line& l : s.lines) {
    expect_columns(l, {v15() ? std::size_t{9} : std::size_t{6}}, "[ADC]");
    const std::size_t key = id(l, 0, "ADC id");
    check_new_id(adcs_, key, l, "ADC");
    Adc a;
    std::size_t c = 1;
    const long long n = integer(l, c++, "ADC sample count");
    if (n <= 0) fail(l.number, "ADC sample count must be positive");
    a.num_samples = static_cast<std::size_t>(n);
    a.dwell_s = number(l, c++, "ADC dwell") * 1e-9;
    a.delay_s = number(l, c++, "ADC delay") * 1e-6;
    if (v15()) {
      a.freq_ppm = number(l, c++, "ADC freq_ppm");
      a.phase_ppm = number(l, c++, "ADC phase_ppm");
    }
    a.freq_offset_Hz = number(l, c++, "ADC frequency offset");
    a.phase_offset_rad = number(l, c++, "ADC phase offset");
    if (v15() && id(l, c, "ADC phase shape id") != 0) warn("line " + std::to_string(l.number) + ": ADC phase modulation shape ignored");
    if (!(a.dwell_s > 0.0)) fail(l.number, "ADC dwell must be positive");
    if (a.delay_s < 0.0) fail(l.number, "ADC delay is negative");
    adcs_[key] = {a, l.number};
  }
}

void Parser::read_delays(const Section& s) {
  if (!legacy()) fail(s.line, "[DELAYS] is a Pulseq 1.3 (and older) section; version " + version_text() + " must not have it");
  for (const Line& l : s.lines) {
    expect_columns(l, {2}, "[DELAYS]");
    const std::size_t key = id(l, 0, "delay id");
    check_new_id(delays_s_, key, l, "delay");
    const double d = number(l, 1, "delay") * 1e-6;
    if (d < 0.0) fail(l.number, "delay is negative");
    delays_s_[key] = d;
  }
}

void Parser::read_extension_specs() {
  for (const Section* s : extension_sections_) {
    const std::vector<std::string_view> head = split(s->name);
    if (head.size() != 3) fail(s->line, "expected \"extension NAME ID\"");
    const Line head_line{s->line, head, s->name};
    const std::size_t type = id(head_line, 2, "extension id");
    if (extension_specs_.count(type)) fail(s->line, "extension id " + std::to_string(type) + " declared twice");
    ExtensionSpec spec;
    spec.name = std::string(head[1]);
    if (spec.name == "LABELSET" || spec.name == "LABELINC") {
      spec.known = true;
      for (const Line& l : s->lines) {
        expect_columns(l, {3}, spec.name);
        const std::size_t key = id(l, 0, "label id");
        if (spec.labels.count(key)) fail(l.number, spec.name + " id " + std::to_string(key) + " defined twice");
        Label label;
        label.op = spec.name == "LABELSET" ? Label::Op::kSet : Label::Op::kInc;
        label.value = static_cast<int>(integer(l, 1, "label value"));
        label.name = std::string(l.tokens[2]);
        for (char ch : label.name)
          if (!std::isupper(static_cast<unsigned char>(ch)) && !std::isdigit(static_cast<unsigned char>(ch)) && ch != '_')
            fail(l.number, "label name \"" + label.name + "\" is not an upper-case identifier");
        spec.labels[key] = label;
      }
    } else {
      warn("line " + std::to_string(s->line) + ": extension " + spec.name + " is not supported; its events are ignored");
    }
    extension_specs_[type] = std::move(spec);
  }
}

void Parser::read_extension_lists(const Section& s) {
  for (const Line& l : s.lines) {
    expect_columns(l, {4}, "[EXTENSIONS]");
    const std::size_t key = id(l, 0, "extension list id");
    check_new_id(extension_rows_, key, l, "extension list");
    extension_rows_[key] = {id(l, 1, "extension type"), id(l, 2, "extension ref"), id(l, 3, "extension next id"), l.number};
  }
}

std::vector<Label> Parser::labels_of(std::size_t ext, const BlockRow& row) const {
  std::vector<Label> labels;
  std::size_t steps = 0;
  while (ext != 0) {
    const auto it = extension_rows_.find(ext);
    if (it == extension_rows_.end()) fail(row.line, "extension list " + std::to_string(ext) + " is not in [EXTENSIONS]");
    if (++steps > extension_rows_.size()) fail(it->second.line, "extension list " + std::to_string(ext) + " loops");
    const ExtensionRow& e = it->second;
    const auto spec = extension_specs_.find(e.type);
    if (spec == extension_specs_.end())
      fail(e.line, "extension type " + std::to_string(e.type) + " has no \"extension NAME " + std::to_string(e.type) + "\" table");
    if (spec->second.known) {
      const auto label = spec->second.labels.find(e.ref);
      if (label == spec->second.labels.end()) fail(e.line, spec->second.name + " " + std::to_string(e.ref) + " is not defined");
      labels.push_back(label->second);
    }
    ext = e.next;
  }
  // The list is stored last-added-first; keep the order in which they were added.
  std::reverse(labels.begin(), labels.end());
  return labels;
}

}  // namespace mrnav::mri::detail
