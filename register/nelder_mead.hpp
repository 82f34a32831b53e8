#pragma once
// Downhill simplex (Nelder & Mead 1965) minimisation of a scalar function of
// n variables without derivatives (thesis 5.1.6): reflection, expansion,
// contraction, shrink; the summary comes back as data.

#include <Eigen/Core>
#include <functional>
#include <string>

namespace mrnav::reg {

struct NelderMeadOptions {
  int max_evaluations = 600;
  double initial_step = 1.0;   // the starting simplex: x0 and x0 + step * e_i
  double x_tolerance = 1e-3;   // stop when every vertex is this close to the best (max norm)
  double f_tolerance = 1e-9;   // ... and the function values differ by less than this
};

struct NelderMeadResult {
  Eigen::VectorXd x;
  double f = 0.0;
  int evaluations = 0;
  int iterations = 0;
  std::string termination;  // "converged" or "max evaluations"
};

NelderMeadResult nelder_mead(const std::function<double(const Eigen::VectorXd&)>& f, const Eigen::VectorXd& x0,
                             const NelderMeadOptions& options = {});

}  // namespace mrnav::reg
