#pragma once
// The rotation of a shaped RF pulse under a constant gradient depends on a
// spin only through its off-resonance df = gamma_bar (G.r + dB). It is
// tabulated over df once per pulse, with the free precession of the pulse's
// duration T factored out so the tabulated part varies slowly:
//   R(df) = Rz(-pi df T) Rt(df) Rz(-pi df T),
// Rt -> identity far off resonance. Step h = 1 / (40 T) keeps linear
// interpolation errors near 1e-4; beyond |df| = max(200 peak B1, 50 / T) the
// pulse acts as free precession (nutation below peak/|df| = 0.5 %).

#include <vector>

#include "sim/rotation.hpp"
#include "sim/sequence_program.hpp"

namespace mrnav::sim {

class RfTable {
 public:
  // `step_Hz` 0: 1 / (40 T).
  RfTable(const ShapedPulse& pulse, double df_min_Hz, double df_max_Hz, double step_Hz = 0.0);

  // Rt(df) by linear interpolation; identity outside the covered range.
  Rotation tilde(double df_Hz) const;
  double duration_s() const { return duration_s_; }
  std::size_t entries() const { return table_.size(); }

  // The exact pulse rotation (product of its pieces) at df: the table's source, and the reference in tests.
  static Rotation exact(const ShapedPulse& pulse, double df_Hz);

 private:
  double df0_ = 0.0, h_ = 1.0, duration_s_ = 0.0;
  std::vector<Rotation> table_;
};

}  // namespace mrnav::sim
