#include "register/nelder_mead.hpp"

#include <algorithm>
#include <numeric>
#include <vector>

namespace mrnav::reg {

NelderMeadResult nelder_mead(const std::function<double(const Eigen::VectorXd&)>& f, const Eigen::VectorXd& x0,
                             const NelderMeadOptions& o) {
  const auto n = x0.size();
  std::vector<Eigen::VectorXd> x(static_cast<std::size_t>(n + 1), x0);
  std::vector<double> fx(static_cast<std::size_t>(n + 1));
  NelderMeadResult r;
  auto eval = [&](const Eigen::VectorXd& p) {
    ++r.evaluations;
    return f(p);
  };
  for (Eigen::Index i = 0; i < n; ++i) x[static_cast<std::size_t>(i + 1)](i) += o.initial_step;
  for (std::size_t i = 0; i < x.size(); ++i) fx[i] = eval(x[i]);
  std::vector<std::size_t> order(x.size());
  r.termination = "max evaluations";
  while (r.evaluations < o.max_evaluations) {
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return fx[a] < fx[b]; });
    const std::size_t best = order.front(), worst = order.back(), second = order[order.size() - 2];
    double spread = 0;
    for (const auto& v : x) spread = std::max(spread, (v - x[best]).cwiseAbs().maxCoeff());
    if (spread < o.x_tolerance && fx[worst] - fx[best] < o.f_tolerance) {
      r.termination = "converged";
      break;
    }
    ++r.iterations;
    Eigen::VectorXd centroid = Eigen::VectorXd::Zero(n);
    for (std::size_t i = 0; i < x.size(); ++i)
      if (i != worst) centroid += x[i];
    centroid /= static_cast<double>(n);
    const Eigen::VectorXd xr = centroid + (centroid - x[worst]);
    const double fr = eval(xr);
    if (fr < fx[best]) {
      const Eigen::VectorXd xe = centroid + 2.0 * (centroid - x[worst]);
      const double fe = eval(xe);
      if (fe < fr) {
        x[worst] = xe;
        fx[worst] = fe;
      } else {
        x[worst] = xr;
        fx[worst] = fr;
      }
      continue;
    }
    if (fr < fx[second]) {
      x[worst] = xr;
      fx[worst] = fr;
      continue;
    }
    // Contraction, outside if the reflection helped a little, inside otherwise.
    const bool outside = fr < fx[worst];
    const Eigen::VectorXd xc = outside ? Eigen::VectorXd(centroid + 0.5 * (xr - centroid))
                                       : Eigen::VectorXd(centroid + 0.5 * (x[worst] - centroid));
    const double fc = eval(xc);
    if (fc < (outside ? fr : fx[worst])) {
      x[worst] = xc;
      fx[worst] = fc;
      continue;
    }
    for (std::size_t i = 0; i < x.size(); ++i) {  // shrink towards the best
      if (i == best) continue;
      x[i] = x[best] + 0.5 * (x[i] - x[best]);
      fx[i] = eval(x[i]);
    }
  }
  const auto best = static_cast<std::size_t>(std::min_element(fx.begin(), fx.end()) - fx.begin());
  r.x = x[best];
  r.f = fx[best];
  return r;
}

}  // namespace mrnav::reg
