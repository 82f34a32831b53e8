#include "mri/sequence_builders.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "mri/sequence_kind.hpp"

namespace mrnav::mri {
namespace {

constexpr double kGradRaster_s = 1e-5;   // gradient and block raster (RasterTimes defaults)
constexpr double kRfRaster_s = 1e-6;
constexpr double kAdcRaster_s = 1e-7;
constexpr double kEps = 1e-9;            // relative slack for raster rounding

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}
std::string ms(double s) { return fmt(s * 1e3) + " ms"; }
std::string mT(double Hz_per_m) { return fmt(Hz_per_m / kGammaBarProton_Hz_per_T * 1e3) + " mT/m"; }

// "from 7.5164 mT/m to 7.5165 mT/m": two values to the digits where they differ.
std::string mT_pair(double from_Hz_per_m, double to_Hz_per_m) {
  const double a = from_Hz_per_m / kGammaBarProton_Hz_per_T * 1e3, b = to_Hz_per_m / kGammaBarProton_Hz_per_T * 1e3;
  char x[40], y[40];
  for (int digits = 4; digits <= 12; ++digits) {
    std::snprintf(x, sizeof x, "%.*g", digits, a);
    std::snprintf(y, sizeof y, "%.*g", digits, b);
    if (std::string(x) != y) break;
  }
  return std::string("from ") + x + " mT/m to " + y + " mT/m";
}

[[noreturn]] void bad(const std::string& parameter, const std::string& what) {
  throw Error(ErrorCode::kInvalidInput, parameter + ": " + what);
}

double ceil_to(double x, double r) { return std::ceil(x / r - kEps) * r; }
double round_to(double x, double r) { return std::round(x / r) * r; }

// Limits in the model's units.
struct Limits {
  double g_Hz_per_m;
  double slew_Hz_per_m_per_s;
};

struct TrapTiming {
  double rise_s = 0.0, flat_s = 0.0;
  double duration() const { return 2.0 * rise_s + flat_s; }
};

// A trapezoid of |area| that lasts exactly `duration` (rise = fall, on the raster) within the limits.
std::optional<TrapTiming> fit_trapezoid(double area, double duration, const Limits& lim) {
  const double a = std::abs(area);
  const long steps = std::lround(duration / kGradRaster_s);
  for (long r = 1; 2 * r <= steps; ++r) {
    const double rise = r * kGradRaster_s;
    const double amp = a / (duration - rise);
    if (amp <= lim.g_Hz_per_m * (1 + kEps) && amp / rise <= lim.slew_Hz_per_m_per_s * (1 + kEps))
      return TrapTiming{rise, (steps - 2 * r) * kGradRaster_s};
  }
  return std::nullopt;
}

double min_trapezoid_duration(double area, const Limits& lim) {
  if (area == 0.0) return 0.0;
  for (long steps = 2; steps < 100000; ++steps)
    if (fit_trapezoid(area, steps * kGradRaster_s, lim)) return steps * kGradRaster_s;
  throw Error(ErrorCode::kInvalidInput, "gradient area " + fmt(area) + " /m needs more than 1 s at these limits");
}

Gradient trapezoid(double area, const TrapTiming& t) {
  Gradient g;
  g.kind = Gradient::Kind::kTrapezoid;
  g.rise_s = g.fall_s = t.rise_s;
  g.flat_s = t.flat_s;
  g.amplitude_Hz_per_m = t.rise_s + t.flat_s > 0.0 ? area / (t.rise_s + t.flat_s) : 0.0;
  return g;
}

// Several logical gradients played together in one block of common (minimum) duration; the timing
// is fitted to the largest area each will ever carry so that every line has the same timing.
struct SharedTiming {
  double duration_s = 0.0;
  std::vector<std::optional<TrapTiming>> timing;  // per requested max area (nullopt: area 0)
};
SharedTiming share_timing(const std::vector<double>& max_areas, const Limits& lim, double at_least_s = 0.0) {
  SharedTiming s;
  s.duration_s = at_least_s;
  for (double a : max_areas) s.duration_s = std::max(s.duration_s, min_trapezoid_duration(a, lim));
  s.duration_s = ceil_to(s.duration_s, kGradRaster_s);
  for (double a : max_areas) {
    if (a == 0.0) {
      s.timing.emplace_back();
      continue;
    }
    auto t = fit_trapezoid(a, s.duration_s, lim);
    if (!t) throw Error(ErrorCode::kInternal, "sequence builder: no trapezoid fits a duration it was sized for");
    s.timing.push_back(t);
  }
  return s;
}

std::optional<Gradient> lobe(double area, const std::optional<TrapTiming>& t) {
  if (!t || area == 0.0) return std::nullopt;
  return trapezoid(area, *t);
}

// Logical (read, phase, slice) -> physical axis and sign.
struct AxisMap {
  int axis[3];
  double sign[3];
};
AxisMap axis_map(Plane plane) {
  const PlaneAxes p = plane_axes(plane);
  const Eigen::Vector3d v[3] = {p.read, p.phase, p.slice};
  AxisMap m{};
  for (int l = 0; l < 3; ++l) {
    Eigen::Index i = 0;
    v[l].cwiseAbs().maxCoeff(&i);
    m.axis[l] = static_cast<int>(i);
    m.sign[l] = v[l][i] >= 0.0 ? 1.0 : -1.0;
  }
  return m;
}

struct Pulse {
  RfPulse rf;
  std::optional<Gradient> slice_select;
  double block_s = 0.0;          // duration of its block
  double center_in_block_s = 0.0;
  double refocus_area = 0.0;     // slice-select moment after the RF centre, negated (what a refocusing lobe needs)
  double total_area = 0.0;       // whole slice-select moment
};

Pulse make_pulse(double flip_rad, double duration_s, RfShape shape, double tbw, double thickness_m,
                 double slice_offset_m, char use, const Limits& lim, const char* duration_name) {
  if (!(duration_s > 0.0)) bad(duration_name, "must be positive");
  const double d = ceil_to(duration_s, 2 * kGradRaster_s);  // centre on the raster
  const std::size_t n = static_cast<std::size_t>(std::lround(d / kRfRaster_s));
  Pulse p;
  RfPulse& rf = p.rf;
  rf.raster_s = kRfRaster_s;
  rf.shape_duration_s = d;
  rf.use = use;
  rf.center_s = d / 2;
  std::vector<double> u(n);
  const double bw = shape == RfShape::kSinc ? tbw / d : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = (static_cast<double>(i) + 0.5) * kRfRaster_s - d / 2;
    if (shape == RfShape::kHard) {
      u[i] = 1.0;
    } else {
      const double x = kPi * bw * t;
      const double sinc = std::abs(x) < 1e-12 ? 1.0 : std::sin(x) / x;
      u[i] = (0.54 + 0.46 * std::cos(2 * kPi * t / d)) * sinc;  // Hamming window
    }
  }
  double peak = 0.0, sum = 0.0;
  for (double x : u) peak = std::max(peak, std::abs(x));
  for (double& x : u) {
    x /= peak;
    sum += x;
  }
  rf.amplitude_Hz = flip_rad / (2 * kPi * sum * kRfRaster_s);
  std::vector<double> magnitude(n), phase(n), t(n);
  for (std::size_t i = 0; i < n; ++i) {
    magnitude[i] = std::abs(u[i]);
    phase[i] = u[i] < 0.0 ? kPi : 0.0;
    t[i] = (static_cast<double>(i) + 0.5) * kRfRaster_s;
  }
  rf.magnitude = std::move(magnitude);
  rf.phase_rad = std::move(phase);
  rf.t_s = std::move(t);
  if (shape == RfShape::kHard) {
    p.block_s = d;
    p.center_in_block_s = d / 2;
    return p;
  }
  const double g = bw / thickness_m;
  if (g > lim.g_Hz_per_m * (1 + kEps))
    bad("encoding.slice_thickness_m", fmt(thickness_m * 1e3) + " mm needs a slice-select gradient of " + mT(g) +
                                          ", above max_amplitude_T_per_m " + mT(lim.g_Hz_per_m) + " (thicker slice or longer " +
                                          duration_name + ")");
  const double rise = std::max(kGradRaster_s, ceil_to(g / lim.slew_Hz_per_m_per_s, kGradRaster_s));
  Gradient ss;
  ss.kind = Gradient::Kind::kTrapezoid;
  ss.amplitude_Hz_per_m = g;
  ss.rise_s = ss.fall_s = rise;
  ss.flat_s = d;
  p.slice_select = ss;
  rf.delay_s = rise;
  rf.freq_offset_Hz = g * slice_offset_m;
  p.block_s = 2 * rise + d;
  p.center_in_block_s = rise + d / 2;
  p.refocus_area = -g * (d / 2 + rise / 2);
  p.total_area = g * (d + rise);
  return p;
}

struct Readout {
  Gradient gx;
  Adc adc;
  double block_s = 0.0;
  double echo_in_block_s = 0.0;  // time of the k = 0 sample (i = N/2)
  double area = 0.0;             // whole readout moment; the prephaser needs -area/2
  double bandwidth_Hz_per_px = 0.0;
};

Readout make_readout(const SequenceParams& p, const Limits& lim) {
  const std::size_t n = p.encoding.matrix[0];
  const double fov = p.encoding.fov_m[0];
  // Dwell on a 0.2 us grid so that half a dwell is on the 0.1 us ADC raster (symmetric readout).
  const double dwell = std::max(2 * kAdcRaster_s, round_to(1.0 / (p.bandwidth_Hz_per_px * static_cast<double>(n)), 2 * kAdcRaster_s));
  const double g = 1.0 / (fov * dwell);
  if (g > lim.g_Hz_per_m * (1 + kEps))
    bad("bandwidth_Hz_per_px", fmt(p.bandwidth_Hz_per_px) + " Hz/px over a " + fmt(fov * 1e3) + " mm FOV needs a readout gradient of " +
                                   mT(g) + ", above max_amplitude_T_per_m " + mT(lim.g_Hz_per_m) + " (lower the bandwidth or enlarge the FOV)");
  Readout r;
  const double rise = std::max(kGradRaster_s, ceil_to(g / lim.slew_Hz_per_m_per_s, kGradRaster_s));
  // Flat top holding N + 1 dwells, centred on the k = 0 sample, so the readout is symmetric.
  const double flat = ceil_to((static_cast<double>(n) + 1) * dwell, 2 * kGradRaster_s);
  r.gx.kind = Gradient::Kind::kTrapezoid;
  r.gx.amplitude_Hz_per_m = g;
  r.gx.rise_s = r.gx.fall_s = rise;
  r.gx.flat_s = flat;
  r.adc.num_samples = n;
  r.adc.dwell_s = dwell;
  r.adc.delay_s = round_to(rise + flat / 2 - (static_cast<double>(n) + 1) * dwell / 2, kAdcRaster_s);
  r.block_s = 2 * rise + flat;
  r.echo_in_block_s = rise + flat / 2;
  r.area = g * (rise + flat);
  r.bandwidth_Hz_per_px = 1.0 / (static_cast<double>(n) * dwell);
  return r;
}

Limits limits_of(const GradientLimits& l) {
  if (!(l.max_amplitude_T_per_m > 0.0)) bad("limits.max_amplitude_T_per_m", "must be positive");
  if (!(l.max_slew_T_per_m_per_s > 0.0)) bad("limits.max_slew_T_per_m_per_s", "must be positive");
  return {l.max_amplitude_T_per_m * kGammaBarProton_Hz_per_T, l.max_slew_T_per_m_per_s * kGammaBarProton_Hz_per_T};
}

void validate(const SequenceParams& p, bool allow_3d, const char* name) {
  const Encoding& e = p.encoding;
  for (int i = 0; i < 3; ++i)
    if (e.matrix[i] == 0) bad("encoding.matrix", "every dimension must be at least 1");
  if (e.matrix[0] < 2 || e.matrix[1] < 1) bad("encoding.matrix", "the readout needs at least 2 samples");
  if (e.matrix[0] > 4096 || e.matrix[1] > 4096 || e.matrix[2] > 1024) bad("encoding.matrix", "too large");
  if (e.is_3d() && !allow_3d) bad("encoding.matrix", std::string(name) + " is built in 2D only (partitions must be 1)");
  for (int i = 0; i < (e.is_3d() ? 3 : 2); ++i)
    if (!(e.fov_m[i] > 0.0) || !std::isfinite(e.fov_m[i])) bad("encoding.fov_m", "must be positive");
  if (!e.is_3d() && !(e.slice_thickness_m > 0.0)) bad("encoding.slice_thickness_m", "must be positive");
  if (e.slices != 1) bad("encoding.slices", "the builders make one slice (or one 3D slab)");
  if (!(p.bandwidth_Hz_per_px > 0.0) || !std::isfinite(p.bandwidth_Hz_per_px)) bad("bandwidth_Hz_per_px", "must be positive");
  if (!(p.te_s >= 0.0) || !std::isfinite(p.te_s)) bad("te_s", "must be 0 (minimum) or positive");
  if (!(p.tr_s >= 0.0) || !std::isfinite(p.tr_s)) bad("tr_s", "must be 0 (minimum) or positive");
  if (!(p.flip_rad >= 0.0) || p.flip_rad > 2 * kPi) bad("flip_rad", "must be in (0, 2 pi]");
  if (!(p.refocus_flip_rad >= 0.0) || p.refocus_flip_rad > 2 * kPi) bad("refocus_flip_rad", "must be in (0, 2 pi]");
  if (p.rf_shape == RfShape::kSinc && !(p.time_bandwidth > 0.0)) bad("time_bandwidth", "must be positive");
}

// Appends blocks, placing logical gradients on their physical axes.
class Assembler {
 public:
  Assembler(Sequence& s, const AxisMap& m) : seq_(s), map_(m) {}

  Block& add(double duration_s, std::optional<Gradient> read = {}, std::optional<Gradient> phase = {},
             std::optional<Gradient> slice = {}) {
    Block b;
    b.duration_s = round_to(duration_s, kGradRaster_s);
    std::optional<Gradient>* logical[3] = {&read, &phase, &slice};
    for (int l = 0; l < 3; ++l) {
      if (!*logical[l]) continue;
      Gradient g = **logical[l];
      g.amplitude_Hz_per_m *= map_.sign[l];
      g.raster_s = kGradRaster_s;
      b.gradient(map_.axis[l]) = g;
    }
    seq_.blocks.push_back(std::move(b));
    return seq_.blocks.back();
  }
  void delay(double duration_s) {
    if (duration_s > kGradRaster_s * 1e-3) add(duration_s);
  }
  Block& pulse(const Pulse& p, double phase_rad, std::optional<Gradient> read = {}, std::optional<Gradient> phase = {}) {
    Block& b = add(p.block_s, read, phase, p.slice_select);
    b.rf = p.rf;
    b.rf->phase_offset_rad = phase_rad;
    return b;
  }
  Block& readout(const Readout& r, double adc_phase_rad, std::size_t line, std::optional<std::size_t> partition) {
    Block& b = add(r.block_s, r.gx);
    b.adc = r.adc;
    b.adc->phase_offset_rad = adc_phase_rad;
    b.labels.push_back({Label::Op::kSet, "LIN", static_cast<int>(line)});
    if (partition) b.labels.push_back({Label::Op::kSet, "PAR", static_cast<int>(*partition)});
    return b;
  }

 private:
  Sequence& seq_;
  AxisMap map_;
};

double ky_of(std::size_t line, const Encoding& e) {
  return (static_cast<double>(line) - static_cast<double>(e.matrix[1] / 2)) / e.fov_m[1];
}
double kz_of(std::size_t par, const Encoding& e) {
  return e.is_3d() ? (static_cast<double>(par) - static_cast<double>(e.matrix[2] / 2)) / e.fov_m[2] : 0.0;
}
double max_ky(const Encoding& e) { return static_cast<double>(e.matrix[1] / 2) / e.fov_m[1]; }
double max_kz(const Encoding& e) { return e.is_3d() ? static_cast<double>(e.matrix[2] / 2) / e.fov_m[2] : 0.0; }

double wrap_phase(double rad) { return std::fmod(rad, 2 * kPi); }

Sequence new_sequence(const std::string& name, const SequenceParams& p) {
  Sequence s;
  s.version_major = 1;
  s.version_minor = 5;
  s.version_revision = 0;
  const Encoding& e = p.encoding;
  const double slab = e.is_3d() ? e.fov_m[2] : e.slice_thickness_m;
  s.definitions["Name"] = name;
  s.definitions["FOV"] = fmt(e.fov_m[0]) + " " + fmt(e.fov_m[1]) + " " + fmt(slab);
  return s;
}

void finish(BuiltSequence& b, const SequenceParams& p, const char* name) {
  b.encoding = p.encoding;
  auto& d = b.sequence.definitions;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", b.te_s);
  d["TE"] = buf;
  std::snprintf(buf, sizeof buf, "%.9g", b.tr_s);
  d["TR"] = buf;
  std::snprintf(buf, sizeof buf, "%.9g", b.bandwidth_Hz_per_px);
  d["ReceiverBandwidthPerPixel"] = buf;
  d["Plane"] = plane_name(p.encoding.plane);
  d["Matrix"] = std::to_string(p.encoding.matrix[0]) + " " + std::to_string(p.encoding.matrix[1]) + " " +
                std::to_string(p.encoding.matrix[2]);
  d["Name"] = name;
  check_gradient_limits(b.sequence, p.limits);
}

double slice_offset(const SequenceParams& p) { return plane_axes(p.encoding.plane).slice.dot(p.encoding.center_m); }

}  // namespace

void check_gradient_limits(const Sequence& sequence, const GradientLimits& limits) {
  const Limits lim = limits_of(limits);
  static const char kAxis[] = {'x', 'y', 'z'};
  double carried[3] = {0.0, 0.0, 0.0};  // value a gradient ended on at the previous block's end
  // A step across a block boundary is allowed up to what the maximum slew
  // reaches in one gradient raster: pypulseq's own rule when it joins blocks,
  // which also covers the rounding of a file's shapes (9 digits, integrated;
  // pypulseq's write_tse.seq joins 0.217 Hz/m apart).
  const double step_Hz_per_m = lim.slew_Hz_per_m_per_s * kGradRaster_s;
  for (std::size_t b = 0; b < sequence.blocks.size(); ++b) {
    const Block& block = sequence.blocks[b];
    for (int a = 0; a < 3; ++a) {
      const std::string where = "block " + std::to_string(b + 1) + ", gradient " + kAxis[a] + ": ";
      const std::optional<Gradient>& g = block.gradient(a);
      if (!g) {
        if (std::abs(carried[a]) > step_Hz_per_m)
          throw Error(ErrorCode::kInvalidInput, where + "drops " + mT_pair(carried[a], 0.0) +
                                                    " at the block start (more than the maximum slew's step in one raster)");
        carried[a] = 0.0;
        continue;
      }
      const std::vector<Gradient::Point> pts = g->breakpoints();
      double start = pts.empty() ? 0.0 : pts.front().value_Hz_per_m;
      if (!pts.empty() && pts.front().t_s > 0.0) start = 0.0;
      if (std::abs(start - carried[a]) > step_Hz_per_m)
        throw Error(ErrorCode::kInvalidInput, where + "jumps " + mT_pair(carried[a], start) +
                                                  " at the block start (more than the maximum slew's step in one raster)");
      for (std::size_t i = 0; i < pts.size(); ++i) {
        if (std::abs(pts[i].value_Hz_per_m) > lim.g_Hz_per_m * (1 + 1e-9))
          throw Error(ErrorCode::kInvalidInput, where + "amplitude " + mT(std::abs(pts[i].value_Hz_per_m)) +
                                                    " exceeds max_amplitude_T_per_m " + mT(lim.g_Hz_per_m));
        if (i == 0) continue;
        const double dt = pts[i].t_s - pts[i - 1].t_s;
        const double dv = std::abs(pts[i].value_Hz_per_m - pts[i - 1].value_Hz_per_m);
        if (dv > 0.0 && (dt <= 0.0 || dv / dt > lim.slew_Hz_per_m_per_s * (1 + 1e-9)))
          throw Error(ErrorCode::kInvalidInput,
                      where + "slew " + (dt > 0.0 ? fmt(dv / dt / kGammaBarProton_Hz_per_T) + " T/m/s" : std::string("infinite")) +
                          " exceeds max_slew_T_per_m_per_s " + fmt(limits.max_slew_T_per_m_per_s) + " T/m/s");
      }
      const bool runs_to_end = !pts.empty() && pts.back().t_s >= block.duration_s - 1e-12;
      carried[a] = runs_to_end ? pts.back().value_Hz_per_m : 0.0;
      if (!runs_to_end && !pts.empty() && std::abs(pts.back().value_Hz_per_m) > 1e-6 * lim.g_Hz_per_m)
        throw Error(ErrorCode::kInvalidInput, where + "ends on " + mT(pts.back().value_Hz_per_m) + " before the block ends");
    }
  }
}

BuiltSequence build_gre(const SequenceParams& p) {
  validate(p, true, "gre");
  const Limits lim = limits_of(p.limits);
  const Encoding& e = p.encoding;
  const bool is3d = e.is_3d();
  const double flip = p.flip_rad > 0.0 ? p.flip_rad : 15.0 * kPi / 180.0;
  const Pulse ex = make_pulse(flip, p.rf_duration_s, p.rf_shape, p.time_bandwidth, is3d ? e.fov_m[2] : e.slice_thickness_m,
                              slice_offset(p), 'e', lim, "rf_duration_s");
  const Readout ro = make_readout(p, lim);
  const double thickness = is3d ? e.fov_m[2] / static_cast<double>(e.matrix[2]) : e.slice_thickness_m;

  const SharedTiming pre = share_timing({ro.area / 2, max_ky(e), std::abs(ex.refocus_area) + max_kz(e)}, lim);
  // Spoilers: the readout moment once more on read, 4 cycles across the slice (partition); phase rewound.
  const double read_spoil = ro.area, slice_spoil = 4.0 / thickness;
  const SharedTiming spoil = share_timing({read_spoil, max_ky(e), slice_spoil + max_kz(e)}, lim);

  BuiltSequence b;
  b.flip_rad = flip;
  b.sequence_variant = "SP";
  const double te_min = (ex.block_s - ex.center_in_block_s) + pre.duration_s + ro.echo_in_block_s;
  b.te_s = p.te_s > 0.0 ? round_to(p.te_s, kGradRaster_s) : te_min;
  if (b.te_s < te_min - 1e-12) bad("te_s", ms(p.te_s) + " is below the minimum " + ms(te_min) + " for these parameters");
  const double te_pad = b.te_s - te_min;
  const double tr_min = ex.block_s + pre.duration_s + te_pad + ro.block_s + spoil.duration_s;
  b.tr_s = p.tr_s > 0.0 ? round_to(p.tr_s, kGradRaster_s) : tr_min;
  if (b.tr_s < tr_min - 1e-12) bad("tr_s", ms(p.tr_s) + " is below the minimum " + ms(tr_min) + " for TE " + ms(b.te_s));
  const double tr_pad = b.tr_s - tr_min;
  b.bandwidth_Hz_per_px = ro.bandwidth_Hz_per_px;
  b.sequence = new_sequence(is3d ? "gre3d" : "gre", p);

  Assembler as(b.sequence, axis_map(e.plane));
  double rf_phase = 0.0, rf_inc = 0.0;
  const double increment = 117.0 * kPi / 180.0;
  auto one_tr = [&](std::size_t line, std::size_t par, bool acquire) {
    const double ky = ky_of(line, e), kz = kz_of(par, e);
    as.pulse(ex, rf_phase);
    as.add(pre.duration_s, lobe(-ro.area / 2, pre.timing[0]), lobe(ky, pre.timing[1]), lobe(ex.refocus_area + kz, pre.timing[2]));
    as.delay(te_pad);
    if (acquire) {
      as.readout(ro, rf_phase, line, is3d ? std::optional<std::size_t>(par) : std::nullopt);
    } else {
      as.add(ro.block_s, ro.gx);
    }
    as.add(spoil.duration_s, lobe(read_spoil, spoil.timing[0]), lobe(-ky, spoil.timing[1]), lobe(slice_spoil - kz, spoil.timing[2]));
    as.delay(tr_pad);
    if (p.rf_spoiling) {
      rf_inc = wrap_phase(rf_inc + increment);
      rf_phase = wrap_phase(rf_phase + rf_inc);
    }
  };
  for (std::size_t d = 0; d < p.dummy_scans; ++d) one_tr(0, 0, false);
  for (std::size_t par = 0; par < e.matrix[2]; ++par)
    for (std::size_t line = 0; line < e.matrix[1]; ++line) one_tr(line, par, true);
  finish(b, p, is3d ? "gre3d" : "gre");
  return b;
}

BuiltSequence build_spin_echo(const SequenceParams& p) {
  validate(p, false, "spin echo");
  const Limits lim = limits_of(p.limits);
  const Encoding& e = p.encoding;
  const double flip = p.flip_rad > 0.0 ? p.flip_rad : kPi / 2;
  const double refocus = p.refocus_flip_rad > 0.0 ? p.refocus_flip_rad : kPi;
  const Pulse ex = make_pulse(flip, p.rf_duration_s, p.rf_shape, p.time_bandwidth, e.slice_thickness_m, slice_offset(p), 'e', lim,
                              "rf_duration_s");
  const Pulse rf180 = make_pulse(refocus, p.refocus_duration_s, p.rf_shape, p.time_bandwidth, e.slice_thickness_m, slice_offset(p),
                                 'r', lim, "refocus_duration_s");
  const Readout ro = make_readout(p, lim);
  // Before the 180: read prephaser of the same sign as the readout (the 180 inverts it), the phase
  // encoding negated for the same reason, and the slice refocusing lobe.
  const SharedTiming pre = share_timing({ro.area / 2, max_ky(e), std::abs(ex.refocus_area)}, lim);
  const double crush = 4.0 / e.slice_thickness_m;  // equal on both sides of the 180: cancels on the echo
  const SharedTiming crusher = share_timing({crush}, lim);
  const SharedTiming spoil = share_timing({ro.area, 4.0 / e.slice_thickness_m}, lim);

  BuiltSequence b;
  b.flip_rad = flip;
  b.sequence_variant = "NONE";
  const double first_half = (ex.block_s - ex.center_in_block_s) + pre.duration_s + crusher.duration_s + rf180.center_in_block_s;
  const double second_half = (rf180.block_s - rf180.center_in_block_s) + crusher.duration_s + ro.echo_in_block_s;
  const double te_min = ceil_to(2 * std::max(first_half, second_half), 2 * kGradRaster_s);
  b.te_s = p.te_s > 0.0 ? round_to(p.te_s, 2 * kGradRaster_s) : te_min;
  if (b.te_s < te_min - 1e-12) bad("te_s", ms(p.te_s) + " is below the minimum " + ms(te_min) + " for these parameters");
  const double d1 = b.te_s / 2 - first_half, d2 = b.te_s / 2 - second_half;
  const double tr_min = ex.center_in_block_s + b.te_s + (ro.block_s - ro.echo_in_block_s) + spoil.duration_s;
  b.tr_s = p.tr_s > 0.0 ? round_to(p.tr_s, kGradRaster_s) : tr_min;
  if (b.tr_s < tr_min - 1e-12) bad("tr_s", ms(p.tr_s) + " is below the minimum " + ms(tr_min) + " for TE " + ms(b.te_s));
  const double tr_pad = b.tr_s - tr_min;
  b.bandwidth_Hz_per_px = ro.bandwidth_Hz_per_px;
  b.sequence = new_sequence("se", p);

  Assembler as(b.sequence, axis_map(e.plane));
  for (std::size_t line = 0; line < e.matrix[1]; ++line) {
    const double ky = ky_of(line, e);
    as.pulse(ex, 0.0);
    as.add(pre.duration_s, lobe(ro.area / 2, pre.timing[0]), lobe(-ky, pre.timing[1]), lobe(ex.refocus_area, pre.timing[2]));
    as.delay(d1);
    as.add(crusher.duration_s, {}, {}, lobe(crush, crusher.timing[0]));
    as.pulse(rf180, kPi / 2);
    as.add(crusher.duration_s, {}, {}, lobe(crush, crusher.timing[0]));
    as.delay(d2);
    as.readout(ro, 0.0, line, std::nullopt);
    as.add(spoil.duration_s, lobe(ro.area, spoil.timing[0]), {}, lobe(4.0 / e.slice_thickness_m, spoil.timing[1]));
    as.delay(tr_pad);
  }
  finish(b, p, "se");
  return b;
}

BuiltSequence build_ssfse(const SequenceParams& p) {
  validate(p, false, "ssfse");
  const Limits lim = limits_of(p.limits);
  const Encoding& e = p.encoding;
  const std::size_t ny = e.matrix[1];
  const double flip = p.flip_rad > 0.0 ? p.flip_rad : kPi / 2;
  const double refocus = p.refocus_flip_rad > 0.0 ? p.refocus_flip_rad : kPi;
  const Pulse ex = make_pulse(flip, p.rf_duration_s, p.rf_shape, p.time_bandwidth, e.slice_thickness_m, slice_offset(p), 'e', lim,
                              "rf_duration_s");
  const Pulse rf180 = make_pulse(refocus, p.refocus_duration_s, p.rf_shape, p.time_bandwidth, e.slice_thickness_m, slice_offset(p),
                                 'r', lim, "refocus_duration_s");
  const Readout ro = make_readout(p, lim);
  const double crush = 4.0 / e.slice_thickness_m;

  // Echo order: linear from the most negative ky, or centric from ky = 0 outwards.
  std::vector<std::size_t> order;
  if (p.phase_order == PhaseOrder::kLinear) {
    for (std::size_t j = 0; j < ny; ++j) order.push_back(j);
  } else {
    const long c = static_cast<long>(ny / 2);
    order.push_back(static_cast<std::size_t>(c));
    for (long s = 1; order.size() < ny; ++s) {
      if (c - s >= 0) order.push_back(static_cast<std::size_t>(c - s));
      if (order.size() < ny && c + s < static_cast<long>(ny)) order.push_back(static_cast<std::size_t>(c + s));
    }
  }
  const std::size_t centre_echo = static_cast<std::size_t>(std::find(order.begin(), order.end(), ny / 2) - order.begin());

  // Between 90 and the first 180: read prephaser (half the readout moment, CPMG), slice refocusing
  // plus the crusher that pairs with the one after the first 180.
  const SharedTiming pre = share_timing({ro.area / 2, std::abs(ex.refocus_area + crush)}, lim);
  // Around each echo: crusher and phase encoding together, rewound symmetrically after the readout.
  const SharedTiming around = share_timing({crush, max_ky(e)}, lim);
  const double half_min_a = (ex.block_s - ex.center_in_block_s) + pre.duration_s + rf180.center_in_block_s;
  const double half_min_b = (rf180.block_s - rf180.center_in_block_s) + around.duration_s + ro.echo_in_block_s;
  const double esp_min = ceil_to(2 * std::max(half_min_a, half_min_b), 2 * kGradRaster_s);
  BuiltSequence b;
  b.flip_rad = flip;
  b.sequence_variant = "SK";
  const double echoes_to_centre = static_cast<double>(centre_echo + 1);
  const double esp = p.te_s > 0.0 ? round_to(p.te_s / echoes_to_centre, 2 * kGradRaster_s) : esp_min;
  if (esp < esp_min - 1e-12)
    bad("te_s", ms(p.te_s) + " gives an echo spacing of " + ms(p.te_s / echoes_to_centre) + ", below the minimum " + ms(esp_min) +
                    " (effective TE is echo " + std::to_string(centre_echo + 1) + " of the train)");
  b.echo_spacing_s = esp;
  b.echo_train_length = ny;
  b.te_s = esp * echoes_to_centre;
  const double d0 = esp / 2 - half_min_a, da = esp / 2 - half_min_b;
  const SharedTiming spoil = share_timing({ro.area, crush}, lim);
  b.bandwidth_Hz_per_px = ro.bandwidth_Hz_per_px;
  b.sequence = new_sequence("ssfse", p);

  Assembler as(b.sequence, axis_map(e.plane));
  as.pulse(ex, 0.0);
  as.add(pre.duration_s, lobe(ro.area / 2, pre.timing[0]), {}, lobe(ex.refocus_area + crush, pre.timing[1]));
  as.delay(d0);
  for (std::size_t k = 0; k < ny; ++k) {
    const double ky = ky_of(order[k], e);
    as.pulse(rf180, kPi / 2);  // CPMG: refocusing about the axis the excitation tipped onto
    as.add(around.duration_s, {}, lobe(ky, around.timing[1]), lobe(crush, around.timing[0]));
    as.delay(da);
    as.readout(ro, 0.0, order[k], std::nullopt);
    as.delay(da);
    as.add(around.duration_s, {}, lobe(-ky, around.timing[1]), lobe(crush, around.timing[0]));
  }
  // The last interval's second half is spent; a spoiler ends the shot.
  as.add(spoil.duration_s, lobe(ro.area, spoil.timing[0]), {}, lobe(crush, spoil.timing[1]));
  const double played = b.sequence.duration_s();
  if (p.tr_s > 0.0 && round_to(p.tr_s, kGradRaster_s) < played - 1e-12)
    bad("tr_s", ms(p.tr_s) + " is shorter than the echo train (" + ms(played) + ")");
  b.tr_s = p.tr_s > 0.0 ? round_to(p.tr_s, kGradRaster_s) : played;
  as.delay(b.tr_s - played);
  finish(b, p, "ssfse");
  return b;
}

BuiltSequence build_bssfp(const SequenceParams& p) {
  validate(p, true, "bssfp");
  const Limits lim = limits_of(p.limits);
  const Encoding& e = p.encoding;
  const bool is3d = e.is_3d();
  const double flip = p.flip_rad > 0.0 ? p.flip_rad : 40.0 * kPi / 180.0;
  const double slab = is3d ? e.fov_m[2] : e.slice_thickness_m;
  const Pulse ex = make_pulse(flip, p.rf_duration_s, p.rf_shape, p.time_bandwidth, slab, slice_offset(p), 'e', lim, "rf_duration_s");
  Pulse prep = ex;
  prep.rf.amplitude_Hz /= 2;  // alpha/2, same shape and slice profile
  const Readout ro = make_readout(p, lim);
  // Prephasers and their mirror-image rewinders share one timing: TE = TR/2 and every axis balanced.
  const SharedTiming pre = share_timing({ro.area / 2, max_ky(e), std::abs(ex.refocus_area) + max_kz(e)}, lim);
  // Preparation: alpha/2 at the opposite phase TR/2 before the first alpha; its slice-select
  // moment (second half) and the first alpha's first half are undone by one lobe of -total.
  const SharedTiming prep_lobe = share_timing({ex.total_area}, lim);
  const double tr_min = ceil_to(std::max(ex.block_s + 2 * pre.duration_s + ro.block_s, 2 * (ex.block_s + prep_lobe.duration_s)),
                                2 * kGradRaster_s);
  BuiltSequence b;
  b.flip_rad = flip;
  b.sequence_variant = "SS";
  b.tr_s = p.tr_s > 0.0 ? round_to(p.tr_s, 2 * kGradRaster_s) : tr_min;
  if (b.tr_s < tr_min - 1e-12) bad("tr_s", ms(p.tr_s) + " is below the minimum " + ms(tr_min) + " for these parameters");
  b.te_s = b.tr_s / 2;
  if (p.te_s > 0.0 && std::abs(p.te_s - b.te_s) > kGradRaster_s)
    bad("te_s", "bSSFP echoes at TR/2 (" + ms(b.te_s) + "); set te_s to 0 or TR/2, not " + ms(p.te_s));
  const double pad = (b.tr_s - (ex.block_s + 2 * pre.duration_s + ro.block_s)) / 2;
  const double prep_gap = b.tr_s / 2 - ex.block_s - prep_lobe.duration_s;
  if (prep_gap < -1e-12)
    bad("tr_s", ms(b.tr_s) + " leaves no room for the alpha/2 preparation (needs " + ms(2 * (ex.block_s + prep_lobe.duration_s)) + ")");
  b.bandwidth_Hz_per_px = ro.bandwidth_Hz_per_px;
  b.sequence = new_sequence(is3d ? "bssfp3d" : "bssfp", p);

  Assembler as(b.sequence, axis_map(e.plane));
  as.pulse(prep, kPi);
  if (ex.slice_select) as.add(prep_lobe.duration_s, {}, {}, lobe(-ex.total_area, prep_lobe.timing[0]));
  as.delay(prep_gap + (ex.slice_select ? 0.0 : prep_lobe.duration_s));
  std::size_t n = 0;
  auto one_tr = [&](std::size_t line, std::size_t par, bool acquire) {
    const double ky = ky_of(line, e), kz = kz_of(par, e);
    const double phase = (n++ % 2) ? kPi : 0.0;
    as.pulse(ex, phase);
    as.add(pre.duration_s, lobe(-ro.area / 2, pre.timing[0]), lobe(ky, pre.timing[1]), lobe(ex.refocus_area + kz, pre.timing[2]));
    as.delay(pad);
    if (acquire) {
      as.readout(ro, phase, line, is3d ? std::optional<std::size_t>(par) : std::nullopt);
    } else {
      as.add(ro.block_s, ro.gx);
    }
    as.add(pre.duration_s, lobe(-ro.area / 2, pre.timing[0]), lobe(-ky, pre.timing[1]), lobe(ex.refocus_area - kz, pre.timing[2]));
    as.delay(pad);
  };
  for (std::size_t d = 0; d < p.dummy_scans; ++d) one_tr(e.matrix[1] / 2, e.matrix[2] / 2, false);
  for (std::size_t par = 0; par < e.matrix[2]; ++par)
    for (std::size_t line = 0; line < e.matrix[1]; ++line) one_tr(line, par, true);
  finish(b, p, is3d ? "bssfp3d" : "bssfp");
  return b;
}

BuiltSequence build_sequence(const std::string& name, const SequenceParams& params) {
  return sequence_kind(name, "sequence", " (or a .seq file)").build(params);
}

}  // namespace mrnav::mri
