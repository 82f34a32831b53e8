#include "sim/material.hpp"

#include <cmath>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace mrnav::sim {
namespace {

// mu0 Ms [T] -> Ms [A/m].
constexpr double ms_from_mu0ms(double mu0_ms_T) { return mu0_ms_T / kMu0_T_m_per_A; }

std::vector<Material> make_library() {
  // Relaxation at 3 T. Water (doped phantom water, not pure water's T1 ~ 3 s) and
  // agarose 2 % as in the thesis' containers; muscle and fat: Stanisz et al.,
  // MRM 54:507 (2005) at 3 T; T2* of gels/tissue a little below T2 (shim limited).
  // Susceptibilities: Schenck, Med. Phys. 23:815 (1996): water -9.05 ppm, air +0.36 ppm,
  // fat ~ -7.8 ppm, PMMA (acrylic) -9.07 ppm.
  // Saturation: chrome steel AISI 52100 mu0 Ms ~ 1.7 T (the thesis' steel spheres), iron 2.15 T,
  // sintered NdFeB remanence ~ 1.3 T (magnetised along B0), the thesis' ferrofluid mu0 Ms = 30 mT.
  return {
      {"water", 1.0, 2.0, 0.08, 0.06, -9.05e-6, 0.0},
      {"agarose", 0.95, 1.5, 0.06, 0.045, -9.05e-6, 0.0},
      {"muscle", 0.8, 1.42, 0.032, 0.028, -9.05e-6, 0.0},
      {"fat", 0.9, 0.37, 0.13, 0.1, -7.8e-6, 0.0},
      {"air", 0.0, 1.0, 1.0, 1.0, 0.36e-6, 0.0},
      {"acrylic", 0.0, 1.0, 1.0, 1.0, -9.07e-6, 0.0},
      {"chrome_steel", 0.0, 1.0, 1.0, 1.0, 0.0, ms_from_mu0ms(1.7)},
      {"iron", 0.0, 1.0, 1.0, 1.0, 0.0, ms_from_mu0ms(2.15)},
      {"ndfeb", 0.0, 1.0, 1.0, 1.0, 0.0, ms_from_mu0ms(1.3)},
      {"ferrofluid", 0.0, 1.0, 1.0, 1.0, 0.0, ms_from_mu0ms(0.030)},
  };
}

}  // namespace

const std::vector<Material>& material_library() {
  static const std::vector<Material> library = make_library();
  return library;
}

const Material& find_material(const std::string& name, const std::string& where) {
  for (const Material& m : material_library())
    if (m.name == name) return m;
  const std::string known = join(material_library(), ", ", [](const auto& m) { return m.name; });
  throw Error(ErrorCode::kInvalidInput, where + ": unknown material \"" + name + "\" (known: " + known + ")");
}

Material read_material(const json::Json& value, const std::string& where) {
  if (value.is_string()) return find_material(value.get<std::string>(), where);
  if (!value.is_object())
    throw Error(ErrorCode::kInvalidInput, where + ": expected a material name or an object of properties");
  json::ObjectReader r(value, where);
  Material m;
  m.name = "custom";
  std::string base;
  r.optional("base", base);
  if (!base.empty()) m = find_material(base, where + ".base");
  r.optional("name", m.name);
  double t1_ms = m.t1_s * 1e3, t2_ms = m.t2_s * 1e3, t2star_ms = -1.0, chi_ppm = m.chi * 1e6;
  double mu0_ms_mT = m.ms_A_per_m * kMu0_T_m_per_A * 1e3;
  r.optional("pd", m.pd);
  r.optional("t1_ms", t1_ms);
  r.optional("t2_ms", t2_ms);
  const bool t2star_given = r.has("t2star_ms");
  r.optional("t2star_ms", t2star_ms);
  r.optional("chi_ppm", chi_ppm);
  r.optional("mu0_ms_mT", mu0_ms_mT);
  r.finish();
  if (!t2star_given) t2star_ms = (base.empty() ? t2_ms : std::min(m.t2star_s * 1e3, t2_ms));
  auto positive = [&](double v, const char* key) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw Error(ErrorCode::kInvalidInput, where + "." + key + ": must be a positive number, got " + std::to_string(v));
  };
  positive(t1_ms, "t1_ms");
  positive(t2_ms, "t2_ms");
  positive(t2star_ms, "t2star_ms");
  if (t2star_ms > t2_ms)
    throw Error(ErrorCode::kInvalidInput, where + ".t2star_ms: T2* (" + std::to_string(t2star_ms) +
                                              " ms) cannot exceed T2 (" + std::to_string(t2_ms) + " ms)");
  if (!(m.pd >= 0.0) || !std::isfinite(m.pd)) throw Error(ErrorCode::kInvalidInput, where + ".pd: must be >= 0");
  if (!std::isfinite(chi_ppm) || std::abs(chi_ppm) > 1e5)
    throw Error(ErrorCode::kInvalidInput, where + ".chi_ppm: not a physical susceptibility");
  if (!(mu0_ms_mT >= 0.0) || mu0_ms_mT > 3000.0)
    throw Error(ErrorCode::kInvalidInput, where + ".mu0_ms_mT: must lie in [0, 3000] mT");
  m.t1_s = t1_ms * 1e-3;
  m.t2_s = t2_ms * 1e-3;
  m.t2star_s = t2star_ms * 1e-3;
  m.chi = chi_ppm * 1e-6;
  m.ms_A_per_m = mu0_ms_mT * 1e-3 / kMu0_T_m_per_A;
  return m;
}

json::Json material_to_json(const Material& m) {
  return json::Json{{"name", m.name},
                    {"pd", m.pd},
                    {"t1_ms", m.t1_s * 1e3},
                    {"t2_ms", m.t2_s * 1e3},
                    {"t2star_ms", m.t2star_s * 1e3},
                    {"chi_ppm", m.chi * 1e6},
                    {"mu0_ms_mT", m.ms_A_per_m * kMu0_T_m_per_A * 1e3}};
}

}  // namespace mrnav::sim
