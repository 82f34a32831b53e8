#include "mri/sequence.hpp"

#include <algorithm>

namespace mrnav::mri {

double RfPulse::duration_s() const { return delay_s + shape_duration_s; }

double Gradient::duration_s() const {
  if (kind == Kind::kTrapezoid) return delay_s + rise_s + flat_s + fall_s;
  return delay_s + shape_duration_s;
}

std::vector<Gradient::Point> Gradient::breakpoints() const {
  std::vector<Point> points;
  const double a = amplitude_Hz_per_m;
  if (kind == Kind::kTrapezoid) {
    points.push_back({delay_s, 0.0});
    points.push_back({delay_s + rise_s, a});
    if (flat_s > 0.0) points.push_back({delay_s + rise_s + flat_s, a});
    points.push_back({delay_s + rise_s + flat_s + fall_s, 0.0});
    return points;
  }
  points.reserve(waveform.size() + 2);
  if (t_s.empty() || t_s.front() > 0.0) points.push_back({delay_s, a * first});
  for (std::size_t i = 0; i < waveform.size(); ++i) points.push_back({delay_s + t_s[i], a * waveform[i]});
  if (t_s.empty() || t_s.back() < shape_duration_s) points.push_back({delay_s + shape_duration_s, a * last});
  return points;
}

double Gradient::area_Hz_s_per_m() const {
  const std::vector<Point> p = breakpoints();
  double area = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i)
    area += 0.5 * (p[i].value_Hz_per_m + p[i - 1].value_Hz_per_m) * (p[i].t_s - p[i - 1].t_s);
  return area;
}

std::vector<double> Sequence::block_starts_s() const {
  std::vector<double> starts(blocks.size() + 1, 0.0);
  for (std::size_t b = 0; b < blocks.size(); ++b) starts[b + 1] = starts[b] + blocks[b].duration_s;
  return starts;
}

double Sequence::duration_s() const { return block_starts_s().back(); }

std::size_t Sequence::adc_count() const {
  return static_cast<std::size_t>(std::count_if(blocks.begin(), blocks.end(), [](const Block& b) { return b.adc.has_value(); }));
}

std::size_t Sequence::sample_count() const {
  std::size_t n = 0;
  for (const Block& b : blocks)
    if (b.adc) n += b.adc->num_samples;
  return n;
}

}  // namespace mrnav::mri
