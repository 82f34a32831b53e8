#include "sim/fast_model.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"
#include "mri/sequence_kind.hpp"
#include "sim/balanced_ssfp.hpp"
#include "sim/rf_table.hpp"
#include "sim/rotation.hpp"
#include "sim/sequence_program.hpp"

namespace mrnav::sim {
namespace {

// Transverse magnetisation right after an excitation at phase 0: +z goes to +y (Mxy = +i,
// docs/simulator.md). The builders' ADC phase follows the RF spoiling phase, and their spin echo
// comes back at +i too (tested against the exact engine), so this is what the reconstruction sees.
const std::complex<double> kEchoPhase(0.0, 1.0);

FastSequence::HardPulse hard_pulse(const mri::RfPulse& rf) {
  FastSequence::HardPulse h;
  h.duration_s = rf.shape_duration_s;
  h.b1_Hz = std::polar(rf.amplitude_Hz * (rf.magnitude.empty() ? 0.0 : rf.magnitude.front()),
                       rf.phase_offset_rad + (rf.phase_rad.empty() ? 0.0 : rf.phase_rad.front()));
  return h;
}

bool is_constant(const mri::RfPulse& rf) {
  for (std::size_t i = 0; i < rf.magnitude.size(); ++i)
    if (rf.magnitude[i] != rf.magnitude.front() || rf.phase_rad[i] != rf.phase_rad.front()) return false;
  return !rf.magnitude.empty();
}

// An instantaneous rotation by `flip` about the transverse axis at `phase` (phase 0 takes +z to +y).
Rotation ideal_rotation(double flip_rad, double phase_rad) { return bloch_rotation(std::polar(flip_rad / (2.0 * kPi), phase_rad), 0.0, 1.0); }

double pulse_phase(const mri::RfPulse& rf) { return rf.phase_offset_rad + (rf.phase_rad.empty() ? 0.0 : rf.phase_rad.front()); }

double pulse_centre_s(const mri::RfPulse& rf) { return rf.delay_s + (rf.center_s >= 0.0 ? rf.center_s : 0.5 * rf.shape_duration_s); }

double flip_of(const mri::RfPulse& rf) {
  std::complex<double> area = 0.0;
  for (std::size_t i = 0; i < rf.magnitude.size(); ++i) area += std::polar(rf.magnitude[i], rf.phase_rad[i]);
  return std::abs(2.0 * kPi * rf.amplitude_Hz * area * rf.raster_s);
}

Scene objects_only(const Scene& s) {
  Scene e = s;
  e.susceptibility_field = false;
  return e;
}

// Contiguous ranges on up to 8 threads; fewer than 4096 items are not worth a thread.
void in_ranges(std::size_t n, const std::function<void(std::size_t, std::size_t)>& work) {
  parallel_ranges(n, n < 4096 ? 1u : std::min(8u, worker_threads(0, n)), work);
}

// Per lattice point, the in-plane chessboard distance (lattice steps, capped at 255) to the nearest point
// of another tissue, of none, or beyond the lattice's edge: a spin whose clearance exceeds a shift's
// steps has the same tissue at its counterpart across it. The translation kernel moves in plane only.
// Two raster passes per plane from the points beside another tissue (clearance 1).
std::vector<std::uint8_t> in_plane_clearance(const std::vector<std::int16_t>& medium, const long n[3]) {
  std::vector<std::uint8_t> c(medium.size(), 255);
  const long nx = n[0], ny = n[1];
  for (long z = 0; z < n[2]; ++z) {
    const std::int16_t* m = medium.data() + nx * ny * z;
    std::uint8_t* d = c.data() + nx * ny * z;
    for (long y = 0; y < ny; ++y)
      for (long x = 0; x < nx; ++x)
        for (long dy = -1; dy <= 1 && d[x + nx * y] == 255; ++dy)
          for (long dx = -1; dx <= 1; ++dx) {
            const long qx = x + dx, qy = y + dy;
            if (qx < 0 || qy < 0 || qx >= nx || qy >= ny || m[qx + nx * qy] != m[x + nx * y]) {
              d[x + nx * y] = 1;
              break;
            }
          }
    auto relax = [&](long x, long y, long qx, long qy) {
      if (qx < 0 || qy < 0 || qx >= nx || qy >= ny) return;
      std::uint8_t& v = d[x + nx * y];
      v = std::min<std::uint8_t>(v, static_cast<std::uint8_t>(std::min(254, int{d[qx + nx * qy]}) + 1));
    };
    for (long y = 0; y < ny; ++y)
      for (long x = 0; x < nx; ++x) {
        relax(x, y, x - 1, y);
        relax(x, y, x - 1, y - 1);
        relax(x, y, x, y - 1);
        relax(x, y, x + 1, y - 1);
      }
    for (long i = nx * ny - 1; i >= 0; --i) {  // backwards
      const long x = i % nx, y = i / nx;
      relax(x, y, x + 1, y);
      relax(x, y, x + 1, y + 1);
      relax(x, y, x, y + 1);
      relax(x, y, x - 1, y + 1);
    }
  }
  return c;
}

// The profile tables' pulses in at most this many pieces (each the mean B1 of the raster samples it
// merges, so the flip on resonance is kept): the builders' 1 us raster gives 2000 for a 2 ms sinc, and
// the table's cost is pieces x entries.
constexpr std::size_t kProfilePieces = 200;

ShapedPulse merged_pieces(const ShapedPulse& p, std::size_t pieces) {
  const std::size_t n = p.b1_Hz.size(), per = (n + pieces - 1) / pieces;
  if (per <= 1) return p;
  ShapedPulse out;
  out.duration_s = p.duration_s;
  for (std::size_t i = 0; i < n; i += per) {
    std::complex<double> area = 0.0;
    double dt = 0.0;
    for (std::size_t j = i; j < std::min(n, i + per); ++j) {
      area += p.b1_Hz[j] * p.dt_s[j];
      dt += p.dt_s[j];
    }
    out.b1_Hz.push_back(area / dt);
    out.dt_s.push_back(dt);
    out.peak_Hz = std::max(out.peak_Hz, std::abs(out.b1_Hz.back()));
  }
  return out;
}

// A slice-selective pulse's rotation over the off-resonance it sees, for a slice at the isocentre (spins
// are placed relative to the slice centre, which the pulse's frequency offset moves). Over |df| < 50 / T,
// about 12 times a time-bandwidth-4 pulse's band; beyond, the table's identity (no excitation): the
// 200 x peak B1 reach the exact engine uses for 0.5 % nutation took 1-2 s for a sinc 180. Steps of
// 1 / (10 T), a fortieth of that band (1000 entries), and the pulse in kProfilePieces: the same NRMSE
// against the exact engine as the engine's 1 / (40 T) on the full raster, to 1e-4
// (tests/sim/fast_model_test.cpp).
std::shared_ptr<const RfTable> slice_profile(const mri::RfPulse& rf) {
  const ShapedPulse pulse = merged_pieces(shaped_pulse(rf, false), kProfilePieces);
  const double t = pulse.duration_s;
  return std::make_shared<const RfTable>(pulse, -50.0 / t, 50.0 / t, 0.1 / t);
}

double dipole_dbz_T(double mu0_moment, const Eigen::Vector3d& d) {
  const double r2 = d.squaredNorm();
  if (r2 < 1e-18) return 0.0;
  return mu0_moment / (4.0 * kPi * r2 * std::sqrt(r2)) * (3.0 * d.z() * d.z() / r2 - 1.0);
}

}  // namespace

// An object's field in its own frame (it moves rigidly): the dipole of its moment, exact and cheap,
// plus the rest (the near field of its shape), tabulated once on one grid (levels_ holds that one level)
// and interpolated trilinearly. That rest is smooth and small away from the object, so the interpolation costs little
// accuracy where the spins keep their signal; beyond 10 half-extents FieldModel itself uses the dipole.
class ObjectFieldTable {
 public:
  ObjectFieldTable(const Scene& scene, std::size_t index) {
    Scene one = scene;
    one.susceptibility_field = false;
    one.objects = {scene.objects[index]};
    field_ = std::make_shared<FieldModel>(one);
    const FieldModel& field = *field_;
    const Shape& shape = one.objects[0].magnetic_shape();
    center_ = shape.center_m;
    mu0_moment_ = kMu0_T_m_per_A * one.objects[0].moment_A_m2(scene.b0_T);
    const double half = 0.5 * (shape.max_corner_m() - shape.min_corner_m()).maxCoeff();
    // Within 2.4 half-extents the field is evaluated directly (its hundreds of kHz need relative accuracy
    // far below what interpolation gives, and few spins lie there); beyond, up to 10 half-extents, the rest
    // is tabulated at half-extent / 2.5.
    inner_half_m_ = 2.4 * half;
    levels_[0] = {10.0 * half, half / 2.5, 0, {}};
    for (Level& l : levels_) {
      l.n = static_cast<long>(std::ceil(2.0 * l.half_m / l.step_m)) + 1;
      l.values.resize(static_cast<std::size_t>(l.n * l.n * l.n));
      in_ranges(static_cast<std::size_t>(l.n), [&](std::size_t k0, std::size_t k1) {
        for (std::size_t k = k0; k < k1; ++k)
          for (long j = 0; j < l.n; ++j)
            for (long i = 0; i < l.n; ++i) {
              const Eigen::Vector3d d(-l.half_m + i * l.step_m, -l.half_m + j * l.step_m,
                                      -l.half_m + static_cast<double>(k) * l.step_m);
              l.values[static_cast<std::size_t>(i + l.n * (j + l.n * static_cast<long>(k)))] =
                  static_cast<float>(field.object_dbz_T(center_ + d) - dipole_dbz_T(mu0_moment_, d));
            }
      });
    }
  }

  void set_center(const Eigen::Vector3d& c) {
    center_ = c;
    field_->set_object_center(0, c);
  }

  double dbz_T(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - center_;
    if (d.cwiseAbs().maxCoeff() < inner_half_m_) return field_->object_dbz_T(p);
    double v = dipole_dbz_T(mu0_moment_, d);
    for (const Level& l : levels_) {
      if (d.cwiseAbs().maxCoeff() >= l.half_m - l.step_m) continue;
      double f[3];
      long i0[3];
      for (int a = 0; a < 3; ++a) {
        const double t = (d[a] + l.half_m) / l.step_m;
        i0[a] = static_cast<long>(std::floor(t));
        f[a] = t - static_cast<double>(i0[a]);
      }
      double sum = 0.0;
      for (int c = 0; c < 8; ++c) {
        const long i = i0[0] + (c & 1), j = i0[1] + ((c >> 1) & 1), k = i0[2] + ((c >> 2) & 1);
        const double w = ((c & 1) ? f[0] : 1 - f[0]) * ((c & 2) ? f[1] : 1 - f[1]) * ((c & 4) ? f[2] : 1 - f[2]);
        sum += w * l.values[static_cast<std::size_t>(i + l.n * (j + l.n * k))];
      }
      return v + sum;
    }
    return v;
  }

 private:
  struct Level {
    double half_m = 0.0, step_m = 0.0;
    long n = 0;
    std::vector<float> values;
  };
  std::shared_ptr<FieldModel> field_;
  Eigen::Vector3d center_;
  double mu0_moment_ = 0.0, inner_half_m_ = 0.0;
  Level levels_[1];
};

namespace {

FastSequence::Kind fast_kind(mri::SequenceKind kind) {
  switch (kind) {
    case mri::SequenceKind::kGradientEcho: return FastSequence::Kind::kGradientEcho;
    case mri::SequenceKind::kSpinEcho: return FastSequence::Kind::kSpinEcho;
    case mri::SequenceKind::kSingleShotFastSpinEcho: return FastSequence::Kind::kFastSpinEcho;
    case mri::SequenceKind::kBalancedSsfp: return FastSequence::Kind::kBalancedSsfp;
  }
  throw Error(ErrorCode::kInternal, "fast model: a sequence kind without its model");
}

}  // namespace

double FastSequence::read_gradient_Hz_per_m() const {
  return bandwidth_Hz_per_px * static_cast<double>(encoding.matrix[0]) / encoding.fov_m[0];
}

std::string fast_model_unsupported_reason(const std::string& name) {
  if (mri::find_sequence_kind(name)) return "";  // every builder's kind has its FastSequence::Kind
  if (name.size() > 4 && name.substr(name.size() - 4) == ".seq")
    return "the fast model does not read Pulseq files (their contrast, k-space order and timing are arbitrary; it "
           "models the builders' Cartesian gre, se, ssfse and bssfp)";
  return "the fast model knows no sequence named '" + name + "'";
}

FastSequence fast_sequence(const std::string& name, const mri::BuiltSequence& built) {
  if (const std::string why = fast_model_unsupported_reason(name); !why.empty())
    throw Error(ErrorCode::kInvalidInput, "fast model: " + why + "; use the exact engine");
  using Kind = FastSequence::Kind;
  FastSequence f;
  f.kind = fast_kind(mri::sequence_kind(name).kind);
  f.encoding = built.encoding;
  f.te_s = built.te_s;
  f.tr_s = built.tr_s;
  f.bandwidth_Hz_per_px = built.bandwidth_Hz_per_px;
  f.phase_cycled = f.kind == Kind::kBalancedSsfp;  // the builder alternates 0/pi
  const mri::PlaneAxes ax = mri::plane_axes(built.encoding.plane);
  // The excitation: the first excitation pulse of the largest flip (bSSFP plays an alpha/2 first).
  const mri::Block* excitation = nullptr;
  double excitation_start_s = 0.0, t = 0.0;
  for (const mri::Block& b : built.sequence.blocks) {
    if (b.rf && mri::rf_role(*b.rf) == 'e' && (!excitation || flip_of(*b.rf) > flip_of(*excitation->rf) * (1 + 1e-9))) {
      excitation = &b;
      excitation_start_s = t;
    }
    t += b.duration_s;
  }
  if (!excitation) throw Error(ErrorCode::kInvalidInput, "fast model: the sequence has no excitation pulse");
  {
    const mri::Block& b = *excitation;
    f.flip_rad = flip_of(*b.rf);
    f.excitation_phase_rad = pulse_phase(*b.rf);
    double g = 0.0;  // the slice gradient on the excitation's flat top (the builders' trapezoids)
    for (int a = 0; a < 3; ++a)
      if (b.gradient(a)) g += ax.slice[a] * b.gradient(a)->amplitude_Hz_per_m;
    f.slice_selective = !built.encoding.is_3d() && std::abs(g) > 0.0;
    f.slice_gradient_Hz_per_m = g;
    if (!f.slice_selective && is_constant(*b.rf)) f.hard_excitation = hard_pulse(*b.rf);
    if (f.slice_selective && f.kind != Kind::kFastSpinEcho) f.excitation_profile = slice_profile(*b.rf);
  }
  // The refocusing: the first refocusing pulse; the echo spacing from the first two (the sequence's
  // own timing, whoever built it).
  std::vector<double> refocus_centres_s;
  t = 0.0;
  for (const mri::Block& b : built.sequence.blocks) {
    if (b.rf && mri::rf_role(*b.rf) == 'r' && refocus_centres_s.size() < 2) {
      if (refocus_centres_s.empty()) {
        f.refocus_flip_rad = flip_of(*b.rf);
        f.refocus_phase_rad = pulse_phase(*b.rf);
        if (f.hard_excitation && is_constant(*b.rf)) f.hard_refocusing = hard_pulse(*b.rf);
        for (int a = 0; a < 3; ++a)
          if (b.gradient(a)) f.refocus_slice_gradient_Hz_per_m += ax.slice[a] * b.gradient(a)->amplitude_Hz_per_m;
        if (f.excitation_profile && f.kind == Kind::kSpinEcho && std::abs(f.refocus_slice_gradient_Hz_per_m) > 0.0)
          f.refocusing_profile = slice_profile(*b.rf);
      }
      refocus_centres_s.push_back(t + pulse_centre_s(*b.rf));
    }
    t += b.duration_s;
  }
  if (refocus_centres_s.size() == 2) f.echo_spacing_s = refocus_centres_s[1] - refocus_centres_s[0];
  if (!(f.flip_rad > 0.0)) throw Error(ErrorCode::kInvalidInput, "fast model: the sequence has no excitation pulse");
  if (f.kind == Kind::kSpinEcho && f.excitation_profile && !f.refocusing_profile)
    f.excitation_profile = nullptr;  // a non-selective refocusing pulse: the ideal profile, as before
  if (f.excitation_profile) {
    const std::complex<double> centre = profiled_echo(f, 1.0, 1.0, 0.0, 0.0);
    if (!(std::abs(centre) > 0.0)) throw Error(ErrorCode::kInvalidInput, "fast model: the slice centre is not excited");
    f.profile_phase = kEchoPhase * std::conj(centre) / std::abs(centre);
  }
  if (f.kind == Kind::kFastSpinEcho && (built.encoding.is_3d() || !(f.echo_spacing_s > 0.0) || !(f.refocus_flip_rad > 0.0)))
    throw Error(ErrorCode::kInvalidInput, "fast model: ssfse needs a 2D echo train with refocusing pulses");
  const std::size_t ny = built.encoding.matrix[1], nz = built.encoding.matrix[2];
  f.line_time_s.assign(ny * nz, -1.0);
  t = 0.0;
  for (const mri::Block& b : built.sequence.blocks) {
    if (b.adc) {
      long lin = -1, par = 0;
      for (const mri::Label& l : b.labels) {
        if (l.name == "LIN") lin = l.value;
        if (l.name == "PAR") par = l.value;
      }
      const std::size_t idx = static_cast<std::size_t>(lin) + ny * static_cast<std::size_t>(par);
      if (lin >= 0 && idx < f.line_time_s.size())
        f.line_time_s[idx] = t + b.adc->delay_s + 0.5 * static_cast<double>(b.adc->num_samples) * b.adc->dwell_s;
    }
    t += b.duration_s;
  }
  if (f.kind == Kind::kFastSpinEcho) {
    // Echo n of the train comes (n + 1) ESP after the excitation's centre.
    const double t_exc = excitation_start_s + pulse_centre_s(*excitation->rf);
    for (double tl : f.line_time_s) {
      const long n = std::lround((tl - t_exc) / f.echo_spacing_s) - 1;
      if (tl < 0.0 || n < 0) throw Error(ErrorCode::kInvalidInput, "fast model: an ssfse line is not read in the echo train");
      f.line_echo.push_back(static_cast<std::size_t>(n));
    }
  }
  return f;
}

EchoTrain echo_train(const FastSequence& s, double f_Hz) {
  EchoTrain t;
  t.echo_spacing_s = s.echo_spacing_s;
  for (std::size_t n : s.line_echo) t.echoes = std::max(t.echoes, n + 1);
  if (s.hard_excitation) {
    t.excitation = bloch_rotation(s.hard_excitation->b1_Hz, f_Hz, s.hard_excitation->duration_s);
    t.excitation_duration_s = s.hard_excitation->duration_s;
  } else {
    t.excitation = ideal_rotation(s.flip_rad, s.excitation_phase_rad);
  }
  if (s.hard_refocusing) {
    t.refocusing = bloch_rotation(s.hard_refocusing->b1_Hz, f_Hz, s.hard_refocusing->duration_s);
    t.refocusing_duration_s = s.hard_refocusing->duration_s;
  } else {
    t.refocusing = ideal_rotation(s.refocus_flip_rad, s.refocus_phase_rad);
  }
  return t;
}

double steady_state_signal(const FastSequence& s, double t1_s, double t2_s) {
  const double e1 = std::exp(-s.tr_s / t1_s), e2 = std::exp(-s.te_s / t2_s);
  const double c = std::cos(s.flip_rad), sn = std::sin(s.flip_rad);
  if (s.kind == FastSequence::Kind::kGradientEcho) return sn * (1.0 - e1) / (1.0 - c * e1) * e2;
  if (s.kind == FastSequence::Kind::kFastSpinEcho) return sn * e2;  // one shot from equilibrium, ideal refocusing
  if (s.kind == FastSequence::Kind::kBalancedSsfp) {  // PHYSICS.md, 0/pi cycling on resonance
    const double e2tr = std::exp(-s.tr_s / t2_s);
    return sn * (1.0 - e1) / (1.0 - (e1 - e2tr) * c - e1 * e2tr) * e2;
  }
  // Spin echo with an ideal 180 at TE/2 and ideal spoiling before each excitation: Mz before the
  // excitation M = (1 - 2 exp(-(TR - TE/2)/T1) + exp(-TR/T1)) / (1 + cos a exp(-TR/T1)).
  const double rest = std::exp(-(s.tr_s - s.te_s / 2.0) / t1_s);
  return sn * (1.0 - 2.0 * rest + e1) / (1.0 + c * e1) * e2;
}

std::complex<double> echo_magnetisation(const FastSequence& s, double t1_s, double t2_s, double f_Hz) {
  if (s.kind == FastSequence::Kind::kBalancedSsfp) {
    BalancedSsfp b;
    b.pulse = s.hard_excitation ? bloch_rotation(s.hard_excitation->b1_Hz, f_Hz, s.hard_excitation->duration_s)
                                : ideal_rotation(s.flip_rad, s.excitation_phase_rad);
    b.pulse_duration_s = s.hard_excitation ? s.hard_excitation->duration_s : 0.0;
    b.tr_s = s.tr_s;
    b.te_s = s.te_s;
    b.alternating = s.phase_cycled;
    return balanced_ssfp_echo(b, t1_s, t2_s, f_Hz);
  }
  if (s.kind == FastSequence::Kind::kFastSpinEcho) {
    const std::vector<std::complex<double>> echoes = cpmg_echoes(echo_train(s, f_Hz), t1_s, t2_s, f_Hz);
    const std::size_t centre = s.line_echo.at(s.encoding.matrix[1] / 2);
    return echoes.at(centre);
  }
  if (!s.hard_excitation) return kEchoPhase * steady_state_signal(s, t1_s, t2_s);
  // The rotation of each pulse about its effective field (B1, f), sim/rotation.hpp; relaxation during the
  // pulses neglected. Mz after the excitation is c_e Mz, the transverse part t_e Mz.
  const Rotation re = bloch_rotation(s.hard_excitation->b1_Hz, f_Hz, s.hard_excitation->duration_s);
  const double c_e = re[8];
  const std::complex<double> t_e(re[2], re[5]);
  const double e1 = std::exp(-s.tr_s / t1_s), e2 = std::exp(-s.te_s / t2_s);
  // The rotation includes the precession over the whole pulse, TE counts from its centre: the gradient
  // echo's exp(-i 2 pi f TE) is undone for the pulse's second half; the spin echo keeps its first half.
  const std::complex<double> half = std::polar(1.0, kPi * f_Hz * s.hard_excitation->duration_s);
  if (s.kind == FastSequence::Kind::kGradientEcho) return t_e * half * (1.0 - e1) / (1.0 - c_e * e1) * e2;
  if (!s.hard_refocusing) return kEchoPhase * steady_state_signal(s, t1_s, t2_s);
  const Rotation rr = bloch_rotation(s.hard_refocusing->b1_Hz, f_Hz, s.hard_refocusing->duration_s);
  const double c_r = rr[8];
  // The refocusing rotation maps M+ to a M+ + b conj(M+): b is the echo.
  const std::complex<double> b(0.5 * (rr[0] - rr[4]), 0.5 * (rr[3] + rr[1]));
  const double eh = std::exp(-0.5 * s.te_s / t1_s), rest = std::exp(-(s.tr_s - 0.5 * s.te_s) / t1_s);
  // Mz before the excitation in the steady state (spoiled before each excitation):
  const double mz = (1.0 - rest + c_r * rest * (1.0 - eh)) / (1.0 - c_r * c_e * e1);
  return b * std::conj(t_e * half) * mz * e2;
}

std::complex<double> profiled_echo(const FastSequence& s, double t1_s, double t2_s, double u_slice_m, double f_Hz) {
  // The excitation's rotation at the spin's place in the profile: Mz after it c_e Mz, the transverse part t_e Mz.
  const Rotation re = s.excitation_profile->tilde(s.slice_gradient_Hz_per_m * u_slice_m + f_Hz);
  const double c_e = re[8];
  const std::complex<double> t_e(re[2], re[5]);
  const double e1 = std::exp(-s.tr_s / t1_s), e2 = std::exp(-s.te_s / t2_s);
  if (s.kind == FastSequence::Kind::kGradientEcho) return s.profile_phase * t_e * (1.0 - e1) / (1.0 - c_e * e1) * e2;
  if (s.kind == FastSequence::Kind::kBalancedSsfp) {
    // The balanced steady state with this rotation as the pulse: the slice gradient's moment is
    // balanced over the TR, so only f precesses (over the whole TR, the pulse's duration included).
    BalancedSsfp b;
    b.pulse = re;
    b.tr_s = s.tr_s;
    b.te_s = s.te_s;
    b.alternating = s.phase_cycled;
    return s.profile_phase * balanced_ssfp_echo(b, t1_s, t2_s, f_Hz);
  }
  // Spin echo: the refocusing pulse's echo coefficient b at its own off-resonance (its slice gradient),
  // as for the hard pulses in echo_magnetisation (crushers keep that pathway alone).
  const Rotation rr = s.refocusing_profile->tilde(s.refocus_slice_gradient_Hz_per_m * u_slice_m + f_Hz);
  const double c_r = rr[8];
  const std::complex<double> b(0.5 * (rr[0] - rr[4]), 0.5 * (rr[3] + rr[1]));
  const double eh = std::exp(-0.5 * s.te_s / t1_s), rest = std::exp(-(s.tr_s - 0.5 * s.te_s) / t1_s);
  const double mz = (1.0 - rest + c_r * rest * (1.0 - eh)) / (1.0 - c_r * c_e * e1);
  return s.profile_phase * b * std::conj(t_e) * mz * e2;
}

FastScanner::FastScanner(const Scene& scene, const FastSequence& seq, const SpinSampling& sampling,
                         const FastOptions& opt)
    : scene_(scene), seq_(seq), opt_(opt), objects_field_(objects_only(scene)) {
  const mri::Encoding& enc = seq.encoding;
  const mri::PlaneAxes ax = mri::plane_axes(enc.plane);
  axis_[0] = ax.read;
  axis_[1] = ax.phase;
  axis_[2] = ax.slice;
  auto last = std::chrono::steady_clock::now();
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const bool tabulate = opt.field_table && scene.objects[o].magnetic_shape().kind != Shape::Kind::kSphere;
    tables_.push_back(tabulate ? std::make_shared<ObjectFieldTable>(scene, o) : nullptr);
    Scene one = objects_only(scene);
    one.objects = {scene.objects[o]};
    single_fields_.push_back(tabulate ? nullptr : std::make_shared<FieldModel>(one));
  }
  auto lap = [&](const char* stage) {
    const auto now = std::chrono::steady_clock::now();
    setup_wall_s_.emplace_back(stage, std::chrono::duration<double>(now - last).count());
    last = now;
  };
  const Scene tissue = without_objects(scene);
  const FieldModel background(tissue);
  lap("field");
  SampledSpins sampled = sample_spins(tissue, background, enc, sampling);
  spins_per_voxel_ = sampled.spins_per_voxel;
  const SpinSet& s = sampled.spins;
  const std::size_t n = s.size();
  // Spatial index: cells of 4 voxels along the encoded axes, the whole slab across a 2D slice.
  const int dims = enc.is_3d() ? 3 : 2;
  for (int a = 0; a < 3; ++a) {
    const double extent = a < dims ? enc.fov_m[a] : sampling.slab_factor * enc.slice_thickness_m;
    cells_[a] = a < dims ? std::max<long>(1, static_cast<long>(enc.matrix[a] / 4)) : 1;
    cell_m_[a] = extent / static_cast<double>(cells_[a]);
    lo_m_[a] = -extent / 2.0;
  }
  auto cell_of = [&](const double u[3]) {
    long c[3];
    for (int a = 0; a < 3; ++a) c[a] = cell_along(a, u[a]);
    return static_cast<std::size_t>(c[0] + cells_[0] * (c[1] + cells_[1] * c[2]));
  };
  const std::size_t ncell = static_cast<std::size_t>(cells_[0] * cells_[1] * cells_[2]);
  std::vector<std::size_t> cell(n), count(ncell + 1, 0);
  std::vector<double> u3(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(s.x_m[i], s.y_m[i], s.z_m[i]) - enc.center_m;
    for (int a = 0; a < 3; ++a) u3[3 * i + a] = d.dot(axis_[a]);
    cell[i] = cell_of(&u3[3 * i]);
    ++count[cell[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) count[c + 1] += count[c];
  cell_start_ = count;
  for (auto& v : u_) v.resize(n);
  f_base_Hz_.resize(n);
  amplitude_.resize(n);
  m0_.resize(n);
  t1_s_.resize(n);
  t2_s_.resize(n);
  std::vector<std::size_t> next(count.begin(), count.end() - 1);
  // For the translation kernel: per cell its one tissue and the background field's range (without
  // the T2' spread).
  std::vector<std::array<float, 3>> media;
  std::vector<int> spin_medium(opt.translation_kernel ? n : 0);
  cell_medium_.assign(ncell, -2);  // -2: no spin yet
  cell_background_lo_Hz_.assign(ncell, std::numeric_limits<float>::infinity());
  cell_background_hi_Hz_.assign(ncell, -std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = next[cell[i]]++;
    if (opt.translation_kernel) {
      const std::array<float, 3> key{static_cast<float>(s.m0[i]), static_cast<float>(1.0 / s.r1_per_s[i]),
                                     static_cast<float>(1.0 / s.r2_per_s[i])};
      auto it = std::find(media.begin(), media.end(), key);
      if (it == media.end()) it = media.insert(media.end(), key);
      int& cm = cell_medium_[cell[i]];
      const int m = static_cast<int>(it - media.begin());
      spin_medium[j] = m;
      cm = cm == -2 || cm == m ? m : -1;
      const float bg = static_cast<float>(kGammaBarProton_Hz_per_T * s.db_T[i]);
      cell_background_lo_Hz_[cell[i]] = std::min(cell_background_lo_Hz_[cell[i]], bg);
      cell_background_hi_Hz_[cell[i]] = std::max(cell_background_hi_Hz_[cell[i]], bg);
    }
    for (int a = 0; a < 3; ++a) u_[a][j] = static_cast<float>(u3[3 * i + a]);
    f_base_Hz_[j] = static_cast<float>(s.off_resonance_Hz[i]);
    amplitude_[j] = static_cast<float>(s.m0[i] * steady_state_signal(seq, 1.0 / s.r1_per_s[i], 1.0 / s.r2_per_s[i]));
    m0_[j] = static_cast<float>(s.m0[i]);
    t1_s_[j] = static_cast<float>(1.0 / s.r1_per_s[i]);
    t2_s_[j] = static_cast<float>(1.0 / s.r2_per_s[i]);
  }
  if (opt.translation_kernel) {  // the sampler's lattice (sim/spin_sampler.cpp): one spin per lattice cell at most
    for (int a = 0; a < 3; ++a) {
      const bool inplane = a < 2 || enc.is_3d();
      lattice_.n[a] = a < 2 ? static_cast<long>(enc.matrix[a]) * sampling.per_voxel_inplane
                            : enc.is_3d() ? static_cast<long>(enc.matrix[2]) * sampling.per_slice
                                          : static_cast<long>(std::ceil(sampling.slab_factor * sampling.per_slice));
      lattice_.half_m[a] = 0.5 * (inplane ? enc.fov_m[a] : sampling.slab_factor * enc.slice_thickness_m);
      lattice_.step_m[a] = 2.0 * lattice_.half_m[a] / static_cast<double>(lattice_.n[a]);
    }
    lattice_.medium.assign(static_cast<std::size_t>(lattice_.n[0] * lattice_.n[1] * lattice_.n[2]), -1);
    std::vector<long> spin_point(n);  // each spin's lattice point (< 0: outside), for the medium and the clearance
    for (std::size_t j = 0; j < n; ++j) {
      const long c = spin_point[j] = lattice_.index(Eigen::Vector3d(u_[0][j], u_[1][j], u_[2][j]));
      if (c >= 0) lattice_.medium[static_cast<std::size_t>(c)] = static_cast<std::int16_t>(std::min(spin_medium[j], 32767));
    }
    const std::vector<std::uint8_t> clearance = in_plane_clearance(lattice_.medium, lattice_.n);
    clearance_steps_.resize(n);
    for (std::size_t j = 0; j < n; ++j)
      clearance_steps_[j] = spin_point[j] < 0 ? 0 : clearance[static_cast<std::size_t>(spin_point[j])];
  }
  {  // a cell not filled like the fullest (air, a wall, an object's hole left out by the sampler) is mixed
    std::size_t filled = 0;
    for (std::size_t c = 0; c < ncell; ++c) filled = std::max(filled, cell_start_[c + 1] - cell_start_[c]);
    for (std::size_t c = 0; c < ncell; ++c)
      if (cell_start_[c + 1] - cell_start_[c] < filled || cell_medium_[c] == -2) cell_medium_[c] = -1;
  }
  if (seq.kind == FastSequence::Kind::kFastSpinEcho) {
    // Echo-train classes: the spins of one T1/T2 share their echoes (their own off-resonance is
    // refocused at every echo, up to the pulses' response: summed directly where that differs).
    std::vector<std::pair<float, float>> relaxation;
    class_of_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::pair<float, float> key(t1_s_[i], t2_s_[i]);
      auto it = std::find(relaxation.begin(), relaxation.end(), key);
      if (it == relaxation.end()) {
        if (relaxation.size() == 255)
          throw Error(ErrorCode::kInvalidInput, "fast model: ssfse handles at most 255 distinct tissue T1/T2 pairs");
        relaxation.push_back(key);
        it = relaxation.end() - 1;
      }
      class_of_[i] = static_cast<std::uint8_t>(it - relaxation.begin());
    }
    const EchoTrain on_resonance = echo_train(seq, 0.0);
    for (const auto& [t1, t2] : relaxation) {
      const std::vector<std::complex<double>> echoes = cpmg_echoes(on_resonance, t1, t2, 0.0);
      std::vector<std::complex<double>>& line = class_line_echo_.emplace_back();
      for (std::size_t e : seq.line_echo) line.push_back(echoes.at(e));
    }
    // Below a 5 % tilt of the hard refocusing pulse's axis (its echo changes by ~0.25 % per pulse) the
    // class's on-resonance echoes serve: against the exact engine, 2 % and 20 % gave the same NRMSE
    // within 1e-3 (tests/sim/fast_model_test.cpp), with no direct sums 7-12 % instead of 3-4 %.
    direct_above_Hz_ = seq.hard_refocusing ? 0.05 * std::abs(seq.hard_refocusing->b1_Hz) : std::numeric_limits<double>::infinity();
  }
  deposits_ = make_deposits();
  lap("spins");
  deposit_parallel(n, [&](Deposits& d, std::size_t a, std::size_t b) {
    for (std::size_t i = a; i < b; ++i) deposit(d, i, f_base_Hz_[i], 1.0);
  });
  lap("simulate");
  tissue_k_ = take_kspace(deposits_);
  lap("reconstruct");
}

FastScanner::Deposits FastScanner::make_deposits() const {
  Deposits d;
  for (std::size_t c = 0; c < std::max<std::size_t>(1, class_line_echo_.size()); ++c) d.grids.emplace_back(seq_.encoding, opt_.grid);
  if (seq_.kind == FastSequence::Kind::kFastSpinEcho) d.direct_k.assign(seq_.encoding.matrix[0] * seq_.encoding.matrix[1], 0.0);
  return d;
}

void FastScanner::Deposits::absorb(Deposits& other) {
  for (std::size_t c = 0; c < grids.size(); ++c) grids[c].absorb(other.grids[c]);
  for (std::size_t i = 0; i < direct_k.size(); ++i) direct_k[i] += std::exchange(other.direct_k[i], 0.0);
}

std::vector<std::complex<double>> FastScanner::take_kspace(Deposits& from) const {
  if (class_line_echo_.empty()) return from.grids[0].take_kspace();
  std::vector<std::complex<double>> k(from.direct_k.size(), 0.0);
  std::swap(k, from.direct_k);
  const std::size_t nx = seq_.encoding.matrix[0];
  for (std::size_t c = 0; c < from.grids.size(); ++c) {
    const std::vector<std::complex<double>> kc = from.grids[c].take_kspace();
    for (std::size_t line = 0; line < class_line_echo_[c].size(); ++line) {
      const std::complex<double> w = class_line_echo_[c][line];
      for (std::size_t i = nx * line; i < nx * (line + 1); ++i) k[i] += kc[i] * w;
    }
  }
  return k;
}

void FastScanner::deposit_parallel(std::size_t n, const std::function<void(Deposits&, std::size_t, std::size_t)>& work) {
  if (n < 20000 || worker_threads(0, n) < 2) return work(deposits_, 0, n);
  if (!deposits2_) deposits2_ = std::make_unique<Deposits>(make_deposits());
  run_workers(2, [&](unsigned t) { t == 0 ? work(deposits_, 0, n / 2) : work(*deposits2_, n / 2, n); });
  deposits_.absorb(*deposits2_);
}

std::complex<double> FastScanner::echo_value(std::size_t i, double f_Hz, double u_slice) const {
  const double m0 = m0_[i];
  if (seq_.excitation_profile) {
    const std::complex<double> v = m0 * profiled_echo(seq_, t1_s_[i], t2_s_[i], u_slice, f_Hz);
    return seq_.kind == FastSequence::Kind::kGradientEcho ? v * std::polar(1.0, -2.0 * kPi * f_Hz * seq_.te_s) : v;
  }
  switch (seq_.kind) {
    case FastSequence::Kind::kGradientEcho:
      return (seq_.hard_excitation ? m0 * echo_magnetisation(seq_, t1_s_[i], t2_s_[i], f_Hz) : kEchoPhase * double(amplitude_[i])) *
             std::polar(1.0, -2.0 * kPi * f_Hz * seq_.te_s);
    case FastSequence::Kind::kSpinEcho:
      return seq_.hard_excitation ? m0 * echo_magnetisation(seq_, t1_s_[i], t2_s_[i], f_Hz) : kEchoPhase * double(amplitude_[i]);
    case FastSequence::Kind::kBalancedSsfp: return m0 * echo_magnetisation(seq_, t1_s_[i], t2_s_[i], f_Hz);
    case FastSequence::Kind::kFastSpinEcho: return m0;  // its class's echoes weight each line (take_kspace)
  }
  return 0.0;
}

void FastScanner::deposit(Deposits& into, std::size_t i, double f_Hz, double sign, const Eigen::Vector3d& placed_m) const {
  Eigen::Vector3d u(u_[0][i], u_[1][i], u_[2][i]);
  u += placed_m;
  if (outside_ideal_slice(u[2], f_Hz)) return;
  u[0] += f_Hz / seq_.read_gradient_Hz_per_m();
  if (std::abs(f_Hz) > direct_above_Hz_)
    return deposit_direct(into, u, sign * m0_[i] / spins_per_voxel_, t1_s_[i], t2_s_[i], f_Hz);
  const std::complex<double> v = echo_value(i, f_Hz, u[2]);
  // Beyond the profile's flanks a spin is barely excited: below 1e-4 of its M0 it is left out (a
  // slab of two slice thicknesses holds about as many such spins as excited ones).
  if (seq_.excitation_profile && std::norm(v) < 1e-8 * double(m0_[i]) * double(m0_[i])) return;
  into.grids[class_of_.empty() ? 0 : class_of_[i]].deposit(u, v * (sign / spins_per_voxel_));
}

bool FastScanner::outside_ideal_slice(double u_slice, double f_Hz) const {
  if (!seq_.slice_selective || seq_.excitation_profile) return false;  // the profile weights it (echo_value)
  return std::abs(u_slice + f_Hz / seq_.slice_gradient_Hz_per_m) > 0.5 * seq_.encoding.slice_thickness_m;
}

void FastScanner::deposit_direct(Deposits& into, const Eigen::Vector3d& u, double m0, double t1_s, double t2_s,
                                 double f_Hz) const {
  // The acquired samples themselves (sample n at k = (n - floor(N/2)) / FOV, as take_kspace gives them),
  // each line with this spin's own echo.
  const std::vector<std::complex<double>> echoes = cpmg_echoes(echo_train(seq_, f_Hz), t1_s, t2_s, f_Hz);
  const std::size_t nx = seq_.encoding.matrix[0], ny = seq_.encoding.matrix[1];
  auto phases = [&](int a, std::size_t n) {
    std::vector<std::complex<double>> e(n);
    for (std::size_t i = 0; i < n; ++i)
      e[i] = std::polar(1.0, -2.0 * kPi * (static_cast<double>(i) - static_cast<double>(n / 2)) / seq_.encoding.fov_m[a] * u[a]);
    return e;
  };
  const std::vector<std::complex<double>> ex = phases(0, nx), ey = phases(1, ny);
  for (std::size_t j = 0; j < ny; ++j) {
    const std::complex<double> c = m0 * echoes[seq_.line_echo[j]] * ey[j];
    std::complex<double>* line = into.direct_k.data() + nx * j;
    for (std::size_t i = 0; i < nx; ++i) line[i] += c * ex[i];
  }
}

double FastScanner::region_radius_m(std::size_t index) const {
  const MagneticObject& o = scene_.objects.at(index);
  const double mu0_m = kMu0_T_m_per_A * std::abs(o.moment_A_m2(scene_.b0_T));
  const double cut_T = region_cutoff_Hz() / kGammaBarProton_Hz_per_T;
  if (!(cut_T > 0.0)) return 1e9;  // every spin
  const Eigen::Vector3d half = 0.5 * (o.shape.max_corner_m() - o.shape.min_corner_m());
  // The dipole's largest |dBz| at r is 2 mu0 m / (4 pi r^3); a factor 2 on the moment covers the near
  // field of elongated cores (a capsule's end is nearer its charges than its centre is).
  return half.norm() + std::cbrt(2.0 * 2.0 * mu0_m / (4.0 * kPi * cut_T));
}

double FastScanner::region_cutoff_Hz() const {
  // A fraction of a pixel's shift and, for gradient echoes, of a cycle of phase at TE.
  double cut = seq_.bandwidth_Hz_per_px;
  if (seq_.kind == FastSequence::Kind::kGradientEcho) cut = std::min(cut, 1.0 / seq_.te_s);
  if (seq_.kind == FastSequence::Kind::kBalancedSsfp) cut = std::min(cut, 1.0 / seq_.tr_s);  // the band period
  return opt_.region_cutoff_px * cut;
}

void FastScanner::set_object_center(std::size_t index, const Eigen::Vector3d& c) {
  MagneticObject& o = scene_.objects.at(index);
  o.move_magnetic_centre_to(c);
  objects_field_.set_object_center(index, o.magnetic_shape().center_m);
  if (tables_[index]) tables_[index]->set_center(o.magnetic_shape().center_m);
  if (single_fields_[index]) single_fields_[index]->set_object_center(0, o.magnetic_shape().center_m);
}

double FastScanner::object_dbz_T(const Eigen::Vector3d& p) const {
  double sum = 0.0;
  for (std::size_t o = 0; o < tables_.size(); ++o) sum += tables_[o] ? tables_[o]->dbz_T(p) : single_fields_[o]->object_dbz_T(p);
  return sum;
}

std::vector<std::complex<double>> FastScanner::kspace_now() {
  return opt_.translation_kernel && scene_.objects.size() == 1 ? kspace_translated() : kspace_region();
}

std::vector<std::complex<double>> FastScanner::kspace_translated() {
  const Eigen::Vector3d c = scene_.objects[0].magnetic_shape().center_m - seq_.encoding.center_m;
  const Eigen::Vector3d u(c.dot(axis_[0]), c.dot(axis_[1]), c.dot(axis_[2]));
  if (kernel_k_.empty() || std::abs(u[2] - kernel_u_[2]) > opt_.kernel_slice_tolerance_m) {
    std::vector<std::complex<double>> k = kspace_region();
    kernel_k_.resize(k.size());
    for (std::size_t i = 0; i < k.size(); ++i) kernel_k_[i] = k[i] - tissue_k_[i];
    kernel_u_ = u;
    return k;
  }
  stats_ = {};
  stats_.translated = true;
  // The whole voxels of the shift move the kernel for good: shifted by them and corrected, it is the
  // object's contribution there (to float rounding on an unjittered lattice, tests/sim/translation_kernel_test),
  // so a frame shifts it by at most half a voxel and its corrections cover a strip that thin, however far
  // the object has gone since the kernel was made.
  Eigen::Vector3d whole = Eigen::Vector3d::Zero();
  for (int a = 0; a < 2; ++a) {
    const double voxel_m = seq_.encoding.fov_m[a] / static_cast<double>(seq_.encoding.matrix[a]);
    whole[a] = std::round((u[a] - kernel_u_[a]) / voxel_m) * voxel_m;
  }
  const Eigen::Vector3d d(u[0] - kernel_u_[0] - whole[0], u[1] - kernel_u_[1] - whole[1], 0.0);
  if (whole != Eigen::Vector3d::Zero()) {
    kernel_k_ = moved_kernel(kernel_u_ + whole, whole, d);  // the object is d beyond that place
    kernel_u_ += whole;
  }
  std::vector<std::complex<double>> k = d == Eigen::Vector3d::Zero() ? kernel_k_ : moved_kernel(u, d, Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < k.size(); ++i) k[i] += tissue_k_[i];
  return k;
}

std::vector<std::complex<double>> FastScanner::moved_kernel(const Eigen::Vector3d& u, const Eigen::Vector3d& d,
                                                             const Eigen::Vector3d& beyond) {
  // Where the scene is not the same at p and p - d (tissue boundaries, air, another background field,
  // the field of view's edge), the shifted kernel is wrong: there the spins are simulated (added) and
  // the kernel's own spins that the shift carried there taken out of it.
  std::vector<std::size_t> here, carried;
  changed_cells(u, d, here, carried);
  // The carried spins go in where the shift put them (a point moved by d is the linear phase the
  // kernel gets), with the opposite sign: one transform for both.
  const Eigen::Vector3d beyond_m = beyond[0] * axis_[0] + beyond[1] * axis_[1];
  deposit_object_change(here, beyond_m, Eigen::Vector3d::Zero(), 1.0);
  deposit_object_change(carried, d[0] * axis_[0] + d[1] * axis_[1] + beyond_m, d, -1.0);
  std::vector<std::complex<double>> k =
      here.empty() && carried.empty() ? std::vector<std::complex<double>>(tissue_k_.size(), 0.0) : take_kspace(deposits_);
  // Sample i of N along an axis is k = (i - N/2) / FOV (the builders' convention); a shift d of
  // everything the object changed multiplies its k-space by exp(-i 2 pi k . d).
  const std::array<std::size_t, 3>& n = seq_.encoding.matrix;
  std::array<std::vector<std::complex<double>>, 3> ramp;
  for (int a = 0; a < 3; ++a) {
    ramp[a].resize(n[a]);
    for (std::size_t i = 0; i < n[a]; ++i) {
      const double kk = (static_cast<double>(i) - static_cast<double>(n[a] / 2)) / seq_.encoding.fov_m[a];
      ramp[a][i] = std::polar(1.0, -2.0 * kPi * kk * d[a]);
    }
  }
  for (std::size_t p = 0; p < n[2]; ++p)
    for (std::size_t j = 0; j < n[1]; ++j) {
      const std::complex<double> line = ramp[1][j] * ramp[2][p];
      const std::size_t base = n[0] * (j + n[1] * p);
      for (std::size_t i = 0; i < n[0]; ++i) k[base + i] += kernel_k_[base + i] * ramp[0][i] * line;
    }
  return k;
}

long FastScanner::cell_along(int a, double u_m) const {
  const double big = 1e6;  // cells; keeps the casts defined for an unbounded radius
  return std::clamp(static_cast<long>(std::clamp(std::floor((u_m - lo_m_[a]) / cell_m_[a]), -big, big)), 0L, cells_[a] - 1);
}

void FastScanner::changed_cells(const Eigen::Vector3d& u, const Eigen::Vector3d& d, std::vector<std::size_t>& here,
                                std::vector<std::size_t>& carried) const {
  const double r = region_radius_m(0);
  const double tolerance_Hz = 0.2 * region_cutoff_Hz();
  auto index = [&](const long c[3]) { return static_cast<std::size_t>(c[0] + cells_[0] * (c[1] + cells_[1] * c[2])); };
  long lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = cell_along(a, u[a] - r);
    hi[a] = cell_along(a, u[a] + r);
  }
  // Per cell: 0 unchanged (or outside the region), 1 changed with the same background field as the cells
  // its kernel spins came from, 2 changed with another. And the cells the changed ones' kernel spins came from.
  enum : std::uint8_t { kSame = 0, kChangedMedium = 1, kChangedField = 2 };
  std::vector<std::uint8_t> state(cell_start_.size() - 1, kSame);
  std::vector<char> source(state.size(), 0);
  long x[3], y[3];
  for (x[2] = lo[2]; x[2] <= hi[2]; ++x[2])
    for (x[1] = lo[1]; x[1] <= hi[1]; ++x[1])
      for (x[0] = lo[0]; x[0] <= hi[0]; ++x[0]) {
        // The cells the kernel's spins for this one came from: its extent moved by -d. An edge cell
        // along a moved axis always changes: the kernel carries spins across the field of view's edge
        // (they would wrap round to the other side), and every spin landing beyond the edge is counted
        // in the edge cell (cell_along clamps), so its sources reach to the end of the index.
        long from[3], to[3];
        const std::size_t cx = index(x);
        bool same = cell_medium_[cx] >= 0;
        for (int a = 0; a < 3; ++a) {
          const double c0 = lo_m_[a] + static_cast<double>(x[a]) * cell_m_[a];
          from[a] = cell_along(a, c0 - d[a]);
          to[a] = cell_along(a, c0 + cell_m_[a] - d[a] - 1e-9);
          if (d[a] == 0.0) continue;
          if (x[a] == 0) from[a] = 0;
          if (x[a] == cells_[a] - 1) to[a] = cells_[a] - 1;
          if (x[a] == 0 || x[a] == cells_[a] - 1) same = false;
        }
        bool medium_same = true, background_same = true;  // over the source cells
        for (y[2] = from[2]; y[2] <= to[2]; ++y[2])
          for (y[1] = from[1]; y[1] <= to[1]; ++y[1])
            for (y[0] = from[0]; y[0] <= to[0]; ++y[0]) {
              const std::size_t cy = index(y);
              medium_same = medium_same && cell_medium_[cy] == cell_medium_[cx];
              background_same = background_same && std::max(cell_background_hi_Hz_[cx], cell_background_hi_Hz_[cy]) -
                                                           std::min(cell_background_lo_Hz_[cx], cell_background_lo_Hz_[cy]) <=
                                                       tolerance_Hz;
            }
        if (same && medium_same && background_same) continue;
        state[cx] = background_same ? kChangedMedium : kChangedField;
        for (y[2] = from[2]; y[2] <= to[2]; ++y[2])
          for (y[1] = from[1]; y[1] <= to[1]; ++y[1])
            for (y[0] = from[0]; y[0] <= to[0]; ++y[0]) source[index(y)] = 1;
      }
  // Within a changed cell only the spins whose counterpart across the shift has another tissue (or none)
  // differ, unless the background field differs too.
  // A spin further from any other tissue than the shift's lattice steps has the same across it.
  double steps = 0.0;
  for (int a = 0; a < 2; ++a) steps = std::max(steps, std::ceil(std::abs(d[a]) / lattice_.step_m[a]));
  auto counterpart_same = [&](std::size_t sp, double sign, std::uint8_t cell_state) {
    if (cell_state != kChangedMedium) return false;
    if (clearance_steps_[sp] > steps) return true;
    const Eigen::Vector3d v(u_[0][sp], u_[1][sp], u_[2][sp]);
    return lattice_.medium_at(v + sign * d) == lattice_.medium_at(v);
  };
  for (std::size_t c = 0; c < state.size(); ++c)
    if (state[c] != kSame)
      for (std::size_t sp = cell_start_[c]; sp < cell_start_[c + 1]; ++sp)
        if (!counterpart_same(sp, -1.0, state[c])) here.push_back(sp);
  // The kernel's spins that the shift put into a changed cell: each source cell's spins once.
  const bool field_changes = std::find(state.begin(), state.end(), kChangedField) != state.end();
  for (std::size_t c = 0; c < state.size(); ++c)
    if (source[c])
      for (std::size_t sp = cell_start_[c]; sp < cell_start_[c + 1]; ++sp) {
        if (!field_changes && clearance_steps_[sp] > steps) continue;  // not carried, wherever it lands
        long landed[3];
        for (int a = 0; a < 3; ++a) landed[a] = cell_along(a, u_[a][sp] + d[a]);
        const std::uint8_t s = state[index(landed)];
        if (s != kSame && !counterpart_same(sp, 1.0, s)) carried.push_back(sp);
      }
}

std::vector<std::size_t> FastScanner::region_candidates() const {
  std::vector<char> seen;  // cells already visited (objects with overlapping regions)
  seen.assign(cell_start_.size() - 1, 0);
  std::vector<std::size_t> candidates;
  for (std::size_t o = 0; o < scene_.objects.size(); ++o) {
    const Eigen::Vector3d c = scene_.objects[o].magnetic_shape().center_m - seq_.encoding.center_m;
    const double r = region_radius_m(o);
    long lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = cell_along(a, c.dot(axis_[a]) - r);
      hi[a] = cell_along(a, c.dot(axis_[a]) + r);
    }
    for (long k = lo[2]; k <= hi[2]; ++k)
      for (long j = lo[1]; j <= hi[1]; ++j)
        for (long i = lo[0]; i <= hi[0]; ++i) {
          const std::size_t cell = static_cast<std::size_t>(i + cells_[0] * (j + cells_[1] * k));
          if (seen[cell]) continue;
          seen[cell] = 1;
          for (std::size_t s = cell_start_[cell]; s < cell_start_[cell + 1]; ++s) candidates.push_back(s);
        }
  }
  return candidates;
}

std::vector<std::complex<double>> FastScanner::kspace_region() {
  stats_ = {};
  deposit_object_change(region_candidates(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 1.0);
  std::vector<std::complex<double>> k = take_kspace(deposits_);
  for (std::size_t i = 0; i < k.size(); ++i) k[i] += tissue_k_[i];
  return k;
}

std::vector<float> FastScanner::region_field_Hz(const std::vector<std::size_t>& candidates, const Eigen::Vector3d& offset_m) const {
  std::vector<float> df(candidates.size());
  in_ranges(candidates.size(), [&](std::size_t a, std::size_t b) {
    for (std::size_t c = a; c < b; ++c) {
      const std::size_t s = candidates[c];
      const Eigen::Vector3d p =
          seq_.encoding.center_m + offset_m + u_[0][s] * axis_[0] + u_[1][s] * axis_[1] + u_[2][s] * axis_[2];
      df[c] = scene_.inside_object(p) ? std::numeric_limits<float>::quiet_NaN()
                                      : static_cast<float>(kGammaBarProton_Hz_per_T * object_dbz_T(p));
    }
  });
  return df;
}

void FastScanner::deposit_object_change(const std::vector<std::size_t>& candidates, const Eigen::Vector3d& offset_m,
                                        const Eigen::Vector3d& placed_m, double sign) {
  const double cut_Hz = region_cutoff_Hz();
  // The objects' field at the candidates in parallel (the costly part), then the deposits in order.
  const std::vector<float> df = region_field_Hz(candidates, offset_m);
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const bool inside = std::isnan(df[c]);
    if (!inside && std::abs(df[c]) <= cut_Hz) continue;
    ++stats_.region_spins;
    stats_.removed_spins += inside;
  }
  deposit_parallel(candidates.size(), [&](Deposits& g, std::size_t a, std::size_t b) {
    for (std::size_t c = a; c < b; ++c) {
      const std::size_t s = candidates[c];
      const bool inside = std::isnan(df[c]);
      if (!inside && std::abs(df[c]) <= cut_Hz) continue;
      deposit(g, s, f_base_Hz_[s], -sign, placed_m);  // out with its tissue contribution
      if (!inside) deposit(g, s, f_base_Hz_[s] + df[c], sign, placed_m);
    }
  });
}

mri::Image FastScanner::image() {
  const auto t0 = std::chrono::steady_clock::now();
  mri::Image img = grid_image(kspace_now());
  stats_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return img;
}

mri::Image FastScanner::image_during(const std::function<std::vector<Eigen::Vector3d>(double)>& centers,
                                     std::size_t segments) {
  const std::vector<double>& lt = seq_.line_time_s;
  if (segments < 1 || std::any_of(lt.begin(), lt.end(), [](double t) { return t < 0.0; }))
    throw Error(ErrorCode::kInvalidInput, "fast model: moving objects need segments >= 1 and every line's time");
  const double first = *std::min_element(lt.begin(), lt.end()), last = *std::max_element(lt.begin(), lt.end());
  const double window = (last - first) / static_cast<double>(segments);
  auto segment_of = [&](double t) {
    return window > 0.0 ? std::min(segments - 1, static_cast<std::size_t>((t - first) / window)) : 0;
  };
  const std::size_t nx = seq_.encoding.matrix[0];
  std::vector<std::complex<double>> k(tissue_k_.size(), 0.0);
  for (std::size_t seg = 0; seg < segments; ++seg) {
    bool used = false;
    for (double t : lt) used = used || segment_of(t) == seg;
    if (!used) continue;
    const std::vector<Eigen::Vector3d> c = centers(first + (static_cast<double>(seg) + 0.5) * window);
    if (c.size() != scene_.objects.size())
      throw Error(ErrorCode::kInvalidInput, "fast model: the trajectory gives " + std::to_string(c.size()) +
                                                " centres for " + std::to_string(scene_.objects.size()) + " objects");
    for (std::size_t o = 0; o < c.size(); ++o) set_object_center(o, c[o]);
    const std::vector<std::complex<double>> ks = kspace_now();
    for (std::size_t line = 0; line < lt.size(); ++line)
      if (segment_of(lt[line]) == seg)
        std::copy_n(ks.begin() + static_cast<std::ptrdiff_t>(nx * line), nx, k.begin() + static_cast<std::ptrdiff_t>(nx * line));
  }
  return grid_image(k);
}

mri::Image FastScanner::full_image() {
  for (std::size_t s = 0; s < amplitude_.size(); ++s) {
    const Eigen::Vector3d p = seq_.encoding.center_m + u_[0][s] * axis_[0] + u_[1][s] * axis_[1] + u_[2][s] * axis_[2];
    if (scene_.inside_object(p)) continue;
    deposit(s, f_base_Hz_[s] + kGammaBarProton_Hz_per_T * object_dbz_T(p), 1.0);
  }
  return grid_image(take_kspace(deposits_));
}

void FastScanner::ProjectionGrid::deposit(double u_axis, double f_Hz, const std::complex<double>& value) {
  grid.deposit(Eigen::Vector3d(u_axis + f_Hz / g_Hz_per_m, 0.0, 0.0), value);
}

std::vector<std::complex<double>> FastScanner::ProjectionGrid::samples() {
  const mri::Image img = grid.image(grid.take_kspace());
  std::vector<std::complex<double>> out(img.complex.dims()[0]);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = std::complex<double>(img.complex(i, 0, 0));
  return out;
}

FastScanner::ProjectionGrid& FastScanner::projection_grid(int axis) {
  const mri::Encoding& enc = seq_.encoding;
  const int dims = enc.is_3d() ? 3 : 2;
  if (axis < 0 || axis >= dims)
    throw Error(ErrorCode::kInvalidInput, "projection: axis " + std::to_string(axis) + " is not encoded");
  std::optional<ProjectionGrid>& kept = projection_grids_[static_cast<std::size_t>(axis)];
  if (!kept) {
    // A 1D readout along `axis` (one phase line), read gradient BW_px N / FOV along `axis`.
    mri::Encoding e1;
    e1.matrix = {enc.matrix[axis], 1, 1};
    e1.fov_m = {enc.fov_m[axis], 1.0, enc.slice_thickness_m};
    const double g_Hz_per_m = seq_.bandwidth_Hz_per_px * static_cast<double>(enc.matrix[axis]) / enc.fov_m[axis];
    kept = ProjectionGrid{BandLimitedGrid(e1, opt_.grid), g_Hz_per_m};
  }
  return *kept;
}

std::complex<double> FastScanner::projected_value(std::size_t s, double f) const {
  std::complex<double> v = echo_value(s, f, u_[2][s]);
  if (!class_of_.empty())  // SSFSE: the echo of the k-space centre line
    v = std::abs(f) > direct_above_Hz_ ? double(m0_[s]) * echo_magnetisation(seq_, t1_s_[s], t2_s_[s], f)
                                       : v * class_line_echo_[class_of_[s]][seq_.encoding.matrix[1] / 2];
  return v / spins_per_voxel_;
}

std::vector<std::complex<double>> FastScanner::projection(int axis) {
  ProjectionGrid& g = projection_grid(axis);
  const mri::Encoding& enc = seq_.encoding;
  for (std::size_t s = 0; s < amplitude_.size(); ++s) {
    const Eigen::Vector3d p = enc.center_m + u_[0][s] * axis_[0] + u_[1][s] * axis_[1] + u_[2][s] * axis_[2];
    if (scene_.inside_object(p)) continue;
    const double f = f_base_Hz_[s] + kGammaBarProton_Hz_per_T * object_dbz_T(p);
    if (outside_ideal_slice(u_[2][s], f)) continue;
    g.deposit(u_[axis][s], f, projected_value(s, f));
  }
  return g.samples();
}

std::vector<std::complex<double>> FastScanner::projection_now(int axis) {
  ProjectionGrid& g = projection_grid(axis);
  // Every spin's object-free value, once (it is the same along every axis): NaN outside the slice.
  if (tissue_value_.empty()) {
    tissue_value_.assign(amplitude_.size(), std::complex<double>(std::numeric_limits<double>::quiet_NaN(), 0.0));
    in_ranges(amplitude_.size(), [&](std::size_t a, std::size_t b) {
      for (std::size_t s = a; s < b; ++s)
        if (!outside_ideal_slice(u_[2][s], f_base_Hz_[s])) tissue_value_[s] = projected_value(s, f_base_Hz_[s]);
    });
  }
  std::optional<std::vector<std::complex<double>>>& tissue = tissue_projection_[static_cast<std::size_t>(axis)];
  if (!tissue) {
    for (std::size_t s = 0; s < amplitude_.size(); ++s)
      if (!std::isnan(tissue_value_[s].real())) g.deposit(u_[axis][s], f_base_Hz_[s], tissue_value_[s]);
    tissue = g.samples();
  }
  // The region's spins (as kspace_region re-simulates them): out with their tissue value, in with
  // their value in the objects' field, unless inside an object. Fields and values in parallel (the
  // costly part), the deposits in order.
  const std::vector<std::size_t> candidates = region_candidates();
  const double cut_Hz = region_cutoff_Hz();
  const std::vector<float> df = region_field_Hz(candidates, Eigen::Vector3d::Zero());
  std::vector<std::complex<double>> in_field(candidates.size(), std::complex<double>(std::numeric_limits<double>::quiet_NaN(), 0.0));
  in_ranges(candidates.size(), [&](std::size_t a, std::size_t b) {
    for (std::size_t c = a; c < b; ++c) {
      const std::size_t s = candidates[c];
      const double f = f_base_Hz_[s] + df[c];
      if (!std::isnan(df[c]) && std::abs(df[c]) > cut_Hz && !outside_ideal_slice(u_[2][s], f)) in_field[c] = projected_value(s, f);
    }
  });
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const std::size_t s = candidates[c];
    const bool inside = std::isnan(df[c]);
    if (!inside && std::abs(df[c]) <= cut_Hz) continue;
    if (!std::isnan(tissue_value_[s].real())) g.deposit(u_[axis][s], f_base_Hz_[s], -tissue_value_[s]);
    if (!std::isnan(in_field[c].real())) g.deposit(u_[axis][s], f_base_Hz_[s] + df[c], in_field[c]);
  }
  std::vector<std::complex<double>> out = g.samples();
  for (std::size_t i = 0; i < out.size(); ++i) out[i] += (*tissue)[i];
  return out;
}

mri::Image FastScanner::grid_image(const std::vector<std::complex<double>>& k) const { return deposits_.grids[0].image(k); }

}  // namespace mrnav::sim
