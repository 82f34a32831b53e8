// The Pulseq reader's blocks: the [BLOCKS] rows resolved against the event
// tables, each block's duration, the first/last values of arbitrary
// gradients before v1.5, and the TotalDuration check.

#include <algorithm>
#include <optional>

#include "mri/internal/pulseq_parser.hpp"

namespace mrnav::mri::detail {
namespace {

constexpr double kTimeTolerance_s = 1e-9;  // far below every raster (100 ns ADC raster)

}  // namespace

void Parser::build() {
  index_sections();
  if (const Section* s = section("[DEFINITIONS]")) read_definitions(*s);
  if (const Section* s = section("[SHAPES]")) read_shapes(*s);
  if (const Section* s = section("[RF]")) read_rf(*s);
  if (const Section* s = section("[GRADIENTS]")) read_gradients(*s);
  if (const Section* s = section("[TRAP]")) read_trapezoids(*s);
  if (const Section* s = section("[ADC]")) read_adcs(*s);
  if (const Section* s = section("[DELAYS]")) read_delays(*s);
  read_extension_specs();
  if (const Section* s = section("[EXTENSIONS]")) read_extension_lists(*s);

  const Section* blocks = section("[BLOCKS]");
  if (!blocks) fail_file("no [BLOCKS] section");
  const std::vector<BlockRow> rows = read_block_rows(*blocks);
  double last_value_Hz_per_m[3] = {0.0, 0.0, 0.0};  // v1.2-1.4 first/last bookkeeping
  seq_.blocks.reserve(rows.size());
  for (const BlockRow& r : rows) {
    Block b = assemble_block(r);
    restore_first_last(b, r, last_value_Hz_per_m);
    seq_.blocks.push_back(std::move(b));
  }
  check_total_duration();
}

std::vector<BlockRow> Parser::read_block_rows(const Section& s) const {
  std::vector<BlockRow> rows;
  std::size_t expected_num = 1;
  for (const Line& l : s.lines) {
    if (legacy()) expect_columns(l, {7, 8}, "[BLOCKS]");
    else expect_columns(l, {8}, "[BLOCKS]");
    BlockRow r;
    r.line = l.number;
    if (id(l, 0, "block number") != expected_num)
      fail(l.number, "block number " + std::string(l.tokens[0]) + ", expected " + std::to_string(expected_num));
    ++expected_num;
    r.duration_or_delay = id(l, 1, legacy() ? "delay id" : "block duration");
    r.rf = id(l, 2, "RF id");
    for (int a = 0; a < 3; ++a) r.g[a] = id(l, 3 + a, "gradient id");
    r.adc = id(l, 6, "ADC id");
    r.ext = l.tokens.size() > 7 ? id(l, 7, "extension id") : 0;
    rows.push_back(r);
  }
  return rows;
}

Block Parser::assemble_block(const BlockRow& r) const {
  Block b;
  const std::string name = "block " + std::to_string(seq_.blocks.size() + 1);
  if (r.rf) {
    const auto it = rfs_.find(r.rf);
    if (it == rfs_.end()) fail(r.line, name + " references RF " + std::to_string(r.rf) + ", which [RF] does not define");
    b.rf = it->second.first;
  }
  for (int a = 0; a < 3; ++a) {
    if (!r.g[a]) continue;
    const auto it = grads_.find(r.g[a]);
    if (it == grads_.end())
      fail(r.line, name + " references gradient " + std::to_string(r.g[a]) + ", which neither [TRAP] nor [GRADIENTS] defines");
    b.gradient(a) = it->second.first;
  }
  if (r.adc) {
    const auto it = adcs_.find(r.adc);
    if (it == adcs_.end()) fail(r.line, name + " references ADC " + std::to_string(r.adc) + ", which [ADC] does not define");
    b.adc = it->second.first;
  }
  b.labels = labels_of(r.ext, r);

  double longest = 0.0;
  if (b.rf) longest = std::max(longest, b.rf->duration_s());
  if (b.adc) longest = std::max(longest, b.adc->duration_s());
  for (int a = 0; a < 3; ++a)
    if (b.gradient(a)) longest = std::max(longest, b.gradient(a)->duration_s());
  if (legacy()) {
    double delay = 0.0;
    if (r.duration_or_delay) {
      const auto it = delays_s_.find(r.duration_or_delay);
      if (it == delays_s_.end())
        fail(r.line, name + " references delay " + std::to_string(r.duration_or_delay) + ", which [DELAYS] does not define");
      delay = it->second;
    }
    b.duration_s = std::max(delay, longest);
  } else {
    b.duration_s = static_cast<double>(r.duration_or_delay) * seq_.raster.block_s;
    if (longest > b.duration_s + kTimeTolerance_s)
      fail(r.line, name + " lasts " + std::to_string(b.duration_s * 1e6) + " us but holds an event of " + std::to_string(longest * 1e6) + " us");
  }
  return b;
}

// First/last of arbitrary gradients before v1.5 (Pulseq MATLAB/pypulseq readers): first is the
// value the same axis ended on in the previous block when that gradient ran to its block's end
// (else 0); last is the end value, from the time shape, or restored from the raster-centre samples
// by alternating extrapolation e[k+1] = 2 w[k] - e[k] starting at first.
void Parser::restore_first_last(Block& b, const BlockRow& r, double last_value_Hz_per_m[3]) const {
  for (int a = 0; a < 3; ++a) {
    std::optional<Gradient>& g = b.gradient(a);
    if (!g || g->kind != Gradient::Kind::kArbitrary) {
      last_value_Hz_per_m[a] = 0.0;
      continue;
    }
    const double amp = g->amplitude_Hz_per_m;
    if (!grad_has_first_last_.at(r.g[a])) {
      if (g->delay_s > 0.0) last_value_Hz_per_m[a] = 0.0;
      const double first_Hz = last_value_Hz_per_m[a];
      double last_Hz = 0.0;
      if (g->time_shaped) {
        last_Hz = amp * g->waveform.back();
      } else {
        double edge = first_Hz;
        for (double w : g->waveform) edge = 2.0 * amp * w - edge;
        last_Hz = edge;
      }
      g->first = amp != 0.0 ? first_Hz / amp : 0.0;
      g->last = amp != 0.0 ? last_Hz / amp : 0.0;
    }
    last_value_Hz_per_m[a] = g->duration_s() + kTimeTolerance_s < b.duration_s ? 0.0 : amp * g->last;
  }
}

// TotalDuration, where written, must agree with the blocks.
void Parser::check_total_duration() {
  const auto it = seq_.definitions.find("TotalDuration");
  if (it == seq_.definitions.end()) return;
  double total = 0.0;
  const std::string& t = it->second;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), total);
  if (ec != std::errc() || end != t.data() + t.size()) fail(section("[DEFINITIONS]")->line, "TotalDuration \"" + t + "\" is not a number");
  const double computed = seq_.duration_s();
  // TotalDuration is printed with ~6 significant digits by the toolboxes.
  if (std::abs(total - computed) > 1e-5 * std::max(1.0, computed) + kTimeTolerance_s)
    warn("TotalDuration " + t + " s differs from the blocks' " + std::to_string(computed) + " s");
}

}  // namespace mrnav::mri::detail
