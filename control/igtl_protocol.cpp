#include "control/igtl_protocol.hpp"

#include <cmath>
#include <complex>

#include "core/error.hpp"

namespace mrnav::control::igtl {
namespace {

Eigen::Vector3d vec3_mT(const std::vector<double>& v, const std::string& where) {
  if (v.size() != 3) throw Error(ErrorCode::kInvalidInput, where + ": expected [x, y, z] in mT/m");
  const Eigen::Vector3d g = Eigen::Vector3d(v[0], v[1], v[2]) * 1e-3;
  if (!g.allFinite()) throw Error(ErrorCode::kInvalidInput, where + ": not finite");
  return g;
}

}  // namespace

json::Json waveform_to_json(const mri::GradientWaveform& w) {
  json::Json t = json::Json::array(), g = json::Json::array();
  for (std::size_t i = 0; i < w.time_s.size(); ++i) {
    t.push_back(w.time_s[i] * 1e3);
    const Eigen::Vector3d& v = w.gradient_T_per_m[i];
    g.push_back({v.x() * 1e3, v.y() * 1e3, v.z() * 1e3});
  }
  return {{"time_ms", t}, {"gradient_mT_per_m", g}};
}

mri::GradientWaveform waveform_from_json(const json::Json& j, const std::string& where) {
  if (!j.is_object()) throw Error(ErrorCode::kInvalidInput, where + ": expected an object");
  json::ObjectReader r(j, where);
  mri::GradientWaveform w;
  if (r.has("duration_ms")) {
    const double d_s = r.required<double>("duration_ms") * 1e-3;
    double ramp_ms = 0.0;
    r.optional("ramp_ms", ramp_ms);
    const Eigen::Vector3d g = vec3_mT(r.required<std::vector<double>>("gradient_mT_per_m"), where + ".gradient_mT_per_m");
    r.finish();
    const double ramp_s = ramp_ms * 1e-3;
    if (!std::isfinite(d_s) || d_s < 0.0 || d_s > 3600.0) throw Error(ErrorCode::kInvalidInput, where + ".duration_ms: outside 0..3.6e6");
    if (!std::isfinite(ramp_s) || ramp_s < 0.0 || 2.0 * ramp_s > d_s) throw Error(ErrorCode::kInvalidInput, where + ".ramp_ms: negative or longer than half the duration");
    if (d_s == 0.0) return w;
    return mri::GradientWaveform::trapezoid(g, ramp_s, d_s - 2.0 * ramp_s);
  }
  const auto t = r.required<std::vector<double>>("time_ms");
  const auto g = r.required<std::vector<std::vector<double>>>("gradient_mT_per_m");
  r.finish();
  if (t.size() != g.size()) throw Error(ErrorCode::kInvalidInput, where + ": time_ms and gradient_mT_per_m differ in length");
  if (t.size() > kMaxBreakpoints) throw Error(ErrorCode::kInvalidInput, where + ": more than " + std::to_string(kMaxBreakpoints) + " breakpoints");
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double ts = t[i] * 1e-3;
    if (!std::isfinite(ts) || (i == 0 ? ts != 0.0 : ts < w.time_s.back()) || ts > 3600.0)
      throw Error(ErrorCode::kInvalidInput, where + ".time_ms[" + std::to_string(i) + "]: times start at 0 and do not decrease");
    w.time_s.push_back(ts);
    w.gradient_T_per_m.push_back(vec3_mT(g[i], where + ".gradient_mT_per_m[" + std::to_string(i) + "]"));
  }
  return w;
}

Eigen::Vector3d read_vec3(json::ObjectReader& r, const char* key, double scale, const std::string& where) {
  const auto v = r.required<std::vector<double>>(key);
  if (v.size() != 3) throw Error(ErrorCode::kInvalidInput, where + "." + key + ": expected [x, y, z]");
  const Eigen::Vector3d out = Eigen::Vector3d(v[0], v[1], v[2]) * scale;
  if (!out.allFinite()) throw Error(ErrorCode::kInvalidInput, where + "." + key + ": not finite");
  return out;
}

json::Json projection_to_json(const mri::AcquiredProjection& p) {
  json::Json re = json::Json::array(), im = json::Json::array();
  for (const std::complex<float>& v : p.profile) re.push_back(v.real()), im.push_back(v.imag());
  return {{"index", p.index},
          {"start_s", p.start_s},
          {"k_center_s", p.k_center_s},
          {"end_s", p.end_s},
          {"arrival_s", p.arrival_s},
          {"axis", {p.axis.x(), p.axis.y(), p.axis.z()}},
          {"center_mm", {p.center_m.x() * 1e3, p.center_m.y() * 1e3, p.center_m.z() * 1e3}},
          {"re", re},
          {"im", im}};
}

mri::AcquiredProjection projection_from_json(const json::Json& j, const std::string& where) {
  if (!j.is_object()) throw Error(ErrorCode::kInvalidInput, where + ": expected an object");
  json::ObjectReader r(j, where);
  mri::AcquiredProjection p;
  p.index = r.required<std::size_t>("index");
  p.start_s = r.required<double>("start_s");
  p.k_center_s = r.required<double>("k_center_s");
  p.end_s = r.required<double>("end_s");
  p.arrival_s = r.required<double>("arrival_s");
  p.axis = read_vec3(r, "axis", 1.0, where);
  if (std::abs(p.axis.norm() - 1.0) > 1e-6) throw Error(ErrorCode::kInvalidInput, where + ".axis: not a unit vector");
  p.center_m = read_vec3(r, "center_mm", 1e-3, where);
  r.array("re", kMaxProjectionSamples);
  r.array("im", kMaxProjectionSamples);
  const auto re = r.required<std::vector<float>>("re"), im = r.required<std::vector<float>>("im");
  r.finish();
  if (re.size() != im.size() || re.empty()) throw Error(ErrorCode::kInvalidInput, where + ": re and im differ in length or are empty");
  for (std::size_t i = 0; i < re.size(); ++i) {
    if (!std::isfinite(re[i]) || !std::isfinite(im[i]))
      throw Error(ErrorCode::kInvalidInput, where + ": sample " + std::to_string(i) + " is not finite");
    p.profile.emplace_back(re[i], im[i]);
  }
  for (double t : {p.start_s, p.k_center_s, p.end_s, p.arrival_s})
    if (!std::isfinite(t)) throw Error(ErrorCode::kInvalidInput, where + ": a time is not finite");
  return p;
}

json::Json frame_timing_to_json(const mri::AcquiredFrame& f) {
  return {{"index", f.index},       {"start_s", f.start_s},     {"end_s", f.end_s},
          {"k_center_s", f.k_center_s}, {"arrival_s", f.arrival_s}, {"repetition_s", f.repetition_s}};
}

void frame_timing_from_json(const json::Json& j, mri::AcquiredFrame& f, const std::string& where) {
  if (!j.is_object()) throw Error(ErrorCode::kInvalidInput, where + ": expected an object");
  json::ObjectReader r(j, where);
  f.index = r.required<std::size_t>("index");
  f.start_s = r.required<double>("start_s");
  f.end_s = r.required<double>("end_s");
  f.k_center_s = r.required<double>("k_center_s");
  f.arrival_s = r.required<double>("arrival_s");
  f.repetition_s = r.required<double>("repetition_s");
  r.finish();
}

}  // namespace mrnav::control::igtl
