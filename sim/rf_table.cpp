#include "sim/rf_table.hpp"

#include <algorithm>
#include <cmath>

#include "core/constants.hpp"
#include "core/log.hpp"
#include "core/parallel.hpp"

namespace mrnav::sim {

Rotation RfTable::exact(const ShapedPulse& pulse, double df) {
  Rotation r = identity_rotation();
  for (std::size_t i = 0; i < pulse.b1_Hz.size(); ++i) r = compose(bloch_rotation(pulse.b1_Hz[i], df, pulse.dt_s[i]), r);
  return r;
}

RfTable::RfTable(const ShapedPulse& pulse, double df_min, double df_max, double step_Hz) : duration_s_(pulse.duration_s) {
  const double reach = std::max(200.0 * pulse.peak_Hz, 50.0 / pulse.duration_s);
  df_min = std::max(df_min, -reach) - 1.0;
  df_max = std::min(df_max, reach) + 1.0;
  if (df_max < df_min) df_max = df_min;  // no spin within reach: a one-entry table
  h_ = step_Hz > 0.0 ? step_Hz : 1.0 / (40.0 * pulse.duration_s);
  std::size_t n = static_cast<std::size_t>(std::ceil((df_max - df_min) / h_)) + 2;
  constexpr std::size_t kMaxEntries = 1u << 20;
  if (n > kMaxEntries) {
    h_ = (df_max - df_min) / static_cast<double>(kMaxEntries - 2);
    n = kMaxEntries;
    log::warning("RF table: off-resonance range needs a coarser step of " + std::to_string(h_) + " Hz");
  }
  df0_ = df_min;
  table_.resize(n);
  parallel_for(n, worker_threads(0, n), [&](std::size_t i) {
    const double df = df0_ + h_ * static_cast<double>(i);
    const double half = kPi * df * duration_s_;
    table_[i] = compose(z_rotation(half), compose(exact(pulse, df), z_rotation(half)));
  });
}

Rotation RfTable::tilde(double df) const {
  const double x = (df - df0_) / h_;
  if (x < 0.0 || x > static_cast<double>(table_.size() - 1)) return identity_rotation();
  const std::size_t i = std::min(static_cast<std::size_t>(x), table_.size() - 2 + (table_.size() == 1));
  if (table_.size() == 1) return table_[0];
  const double f = x - static_cast<double>(i);
  Rotation r;
  for (int k = 0; k < 9; ++k) r[k] = (1.0 - f) * table_[i][k] + f * table_[i + 1][k];
  return r;
}

}  // namespace mrnav::sim
