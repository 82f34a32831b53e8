#include "sim/bloch_ode.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <complex>
#include <vector>

#include "core/constants.hpp"
#include "core/error.hpp"

namespace mrnav::sim {
namespace {

struct Field {
  double wx = 0.0, wy = 0.0, wz = 0.0;  // Omega [rad/s]
  double r1 = 0.0, r2 = 0.0, m0 = 0.0;
};

int bloch_rhs(realtype, N_Vector y, N_Vector ydot, void* user) {
  const Field& f = *static_cast<const Field*>(user);
  const double* m = N_VGetArrayPointer(y);
  double* d = N_VGetArrayPointer(ydot);
  // M x Omega
  d[0] = m[1] * f.wz - m[2] * f.wy - f.r2 * m[0];
  d[1] = m[2] * f.wx - m[0] * f.wz - f.r2 * m[1];
  d[2] = m[0] * f.wy - m[1] * f.wx - f.r1 * (m[2] - f.m0);
  return 0;
}

void check(int flag, const char* what) {
  if (flag < 0) throw Error(ErrorCode::kInternal, std::string("CVODE: ") + what + " failed with flag " + std::to_string(flag));
}

class Integrator {
 public:
  explicit Integrator(const OdeOptions& o) : options_(o) {
    check(SUNContext_Create(nullptr, &ctx_), "SUNContext_Create");
    y_ = N_VNew_Serial(3, ctx_);
    mem_ = CVodeCreate(CV_BDF, ctx_);
    N_VConst(0.0, y_);
    check(CVodeInit(mem_, bloch_rhs, 0.0, y_), "CVodeInit");
    check(CVodeSStolerances(mem_, o.rtol, o.atol), "CVodeSStolerances");
    a_ = SUNDenseMatrix(3, 3, ctx_);
    ls_ = SUNLinSol_Dense(y_, a_, ctx_);
    check(CVodeSetLinearSolver(mem_, ls_, a_), "CVodeSetLinearSolver");
    check(CVodeSetUserData(mem_, &field_), "CVodeSetUserData");
    check(CVodeSetMaxNumSteps(mem_, 1000000), "CVodeSetMaxNumSteps");
  }
  ~Integrator() {
    CVodeFree(&mem_);
    SUNLinSolFree(ls_);
    SUNMatDestroy(a_);
    N_VDestroy(y_);
    SUNContext_Free(&ctx_);
  }
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  // Integrates m over dt under a constant field (the ODE is restarted at every field change).
  void step(double m[3], const Field& f, double dt) {
    if (dt <= 0.0) return;
    field_ = f;
    double* y = N_VGetArrayPointer(y_);
    y[0] = m[0];
    y[1] = m[1];
    y[2] = m[2];
    check(CVodeReInit(mem_, 0.0, y_), "CVodeReInit");
    // Resolve the fastest rotation: at most a tenth of a turn per internal step.
    const double w = std::sqrt(f.wx * f.wx + f.wy * f.wy + f.wz * f.wz);
    check(CVodeSetMaxStep(mem_, w > 0.0 ? 0.6 / w : dt), "CVodeSetMaxStep");
    check(CVodeSetStopTime(mem_, dt), "CVodeSetStopTime");
    realtype t = 0.0;
    check(CVode(mem_, dt, y_, &t, CV_NORMAL), "CVode");
    m[0] = y[0];
    m[1] = y[1];
    m[2] = y[2];
  }

 private:
  OdeOptions options_;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  void* mem_ = nullptr;
  SUNMatrix a_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  Field field_;
};

}  // namespace

mri::RawData simulate_ode(const SequenceProgram& prog, const SpinSet& s, const OdeOptions& options) {
  constexpr double kTwoPi = 2.0 * kPi;
  Integrator ode(options);
  std::vector<std::complex<double>> acc(prog.samples.size());
  for (std::size_t j = 0; j < s.size(); ++j) {
    const Eigen::Vector3d r(s.x_m[j], s.y_m[j], s.z_m[j]);
    Field f;
    f.r1 = s.r1_per_s[j];
    f.r2 = s.r2_per_s[j];
    f.m0 = s.m0[j];
    double m[3] = {0.0, 0.0, s.m0[j]};
    auto free_field = [&](const Eigen::Vector3d& moment, double dt) {
      Field g = f;
      g.wz = kTwoPi * (moment.dot(r) / dt + s.off_resonance_Hz[j]);
      return g;
    };
    auto rf_field = [&](std::complex<double> b1, const Eigen::Vector3d& gradient) {
      Field g = f;
      g.wx = kTwoPi * b1.real();
      g.wy = kTwoPi * b1.imag();
      g.wz = kTwoPi * (gradient.dot(r) + s.off_resonance_Hz[j]);
      return g;
    };
    for (const ProgramOp& op : prog.ops) {
      switch (op.kind) {
        case ProgramOp::Kind::kPrecess: ode.step(m, free_field(op.moment, op.dt_s), op.dt_s); break;
        case ProgramOp::Kind::kSampleRun:
          for (std::size_t k = 0; k < op.count; ++k) {
            if (k > 0) ode.step(m, free_field(op.moment, op.dt_s), op.dt_s);
            acc[op.first_sample + k] += std::complex<double>(m[0], m[1]);
          }
          break;
        case ProgramOp::Kind::kHardRf:
        case ProgramOp::Kind::kRfStep: ode.step(m, rf_field(op.b1_Hz, op.gradient), op.dt_s); break;
        case ProgramOp::Kind::kSpoil:
          m[0] = m[1] = 0.0;
          break;
        case ProgramOp::Kind::kShapedRf: {
          const ShapedPulse& p = prog.pulses[op.pulse];
          const std::complex<double> rot = std::polar(1.0, op.phase_rad);
          for (std::size_t i = 0; i < p.b1_Hz.size(); ++i) ode.step(m, rf_field(p.b1_Hz[i] * rot, op.gradient), p.dt_s[i]);
          break;
        }
      }
    }
  }
  mri::RawData raw;
  raw.readouts.resize(prog.readout_blocks.size());
  for (std::size_t r = 0; r < raw.readouts.size(); ++r) raw.readouts[r].block_index = prog.readout_blocks[r];
  for (std::size_t i = 0; i < acc.size(); ++i) {
    const SampleSlot& slot = prog.samples[i];
    raw.readouts[slot.readout].time_s.push_back(slot.time_s);
    raw.readouts[slot.readout].samples.push_back(acc[i] * slot.demodulation);
  }
  return raw;
}

}  // namespace mrnav::sim
