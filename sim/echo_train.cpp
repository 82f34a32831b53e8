#include "sim/echo_train.hpp"

#include <algorithm>
#include <cmath>

#include "core/constants.hpp"

namespace mrnav::sim {
namespace {

// A rotation of (Mx, My, Mz) acting on (F+, F-, Z) of each dephasing order: F+' = a F+ + b F- + c Z,
// F-' = conj(b) F+ + conj(a) F- + conj(c) Z, Z' = d F+ + conj(d) F- + e Z.
struct PhaseGraphPulse {
  std::complex<double> a, b, c, d;
  double e;
  explicit PhaseGraphPulse(const Rotation& r)
      : a(0.5 * std::complex<double>(r[0] + r[4], r[3] - r[1])),
        b(0.5 * std::complex<double>(r[0] - r[4], r[3] + r[1])),
        c(r[2], r[5]),
        d(0.5 * std::complex<double>(r[6], -r[7])),
        e(r[8]) {}
};

class PhaseGraph {
 public:
  explicit PhaseGraph(std::size_t orders) : fp_(orders + 1), fm_(orders + 1), z_(orders + 1) { z_[0] = 1.0; }

  void pulse(const PhaseGraphPulse& p) {
    for (std::size_t k = 0; k <= top_; ++k) {
      const std::complex<double> fp = fp_[k], fm = fm_[k], z = z_[k];
      fp_[k] = p.a * fp + p.b * fm + p.c * z;
      fm_[k] = std::conj(p.b) * fp + std::conj(p.a) * fm + std::conj(p.c) * z;
      z_[k] = p.d * fp + std::conj(p.d) * fm + p.e * z;
    }
  }

  // Free precession and relaxation over t, then one unit of dephasing. Orders above `useful` (the
  // half intervals left to the last echo: one order back towards 0 per interval) never echo again.
  void interval(double t_s, double t1_s, double t2_s, double f_Hz, std::size_t useful) {
    top_ = std::min(top_, useful);
    const double e1 = std::exp(-t_s / t1_s), e2 = std::exp(-t_s / t2_s);
    const std::complex<double> turn = std::polar(e2, -2.0 * kPi * f_Hz * t_s);
    for (std::size_t k = 0; k <= top_; ++k) {
      fp_[k] *= turn;
      fm_[k] *= std::conj(turn);
      z_[k] *= e1;
    }
    z_[0] += 1.0 - e1;
    if (top_ + 1 < fp_.size()) ++top_;
    for (std::size_t k = top_; k > 0; --k) fp_[k] = fp_[k - 1];
    for (std::size_t k = 0; k < top_; ++k) fm_[k] = fm_[k + 1];
    fm_[top_] = 0.0;
    fp_[0] = std::conj(fm_[0]);
  }

  std::complex<double> echo() const { return fp_[0]; }

 private:
  std::vector<std::complex<double>> fp_, fm_, z_;
  std::size_t top_ = 0;  // highest order populated
};

}  // namespace

std::vector<std::complex<double>> cpmg_echoes(const EchoTrain& t, double t1_s, double t2_s, double f_Hz) {
  // 2n + 1 half intervals reach echo n; orders beyond the remaining half intervals cannot come back.
  PhaseGraph graph(2 * t.echoes + 1);
  const PhaseGraphPulse excitation(t.excitation), refocusing(t.refocusing);
  const double half = 0.5 * t.echo_spacing_s;
  graph.pulse(excitation);
  std::size_t left = 2 * t.echoes + 1;  // half intervals to the last echo
  graph.interval(half - 0.5 * (t.excitation_duration_s + t.refocusing_duration_s), t1_s, t2_s, f_Hz, left--);
  std::vector<std::complex<double>> echoes(t.echoes);
  for (std::size_t n = 0; n < t.echoes; ++n) {
    graph.pulse(refocusing);
    graph.interval(half - 0.5 * t.refocusing_duration_s, t1_s, t2_s, f_Hz, left--);
    echoes[n] = graph.echo();
    if (n + 1 < t.echoes) graph.interval(half - 0.5 * t.refocusing_duration_s, t1_s, t2_s, f_Hz, left--);
  }
  return echoes;
}

}  // namespace mrnav::sim
