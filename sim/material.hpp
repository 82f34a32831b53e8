#pragma once
// Materials of phantoms and magnetic objects. Tissue-like materials carry the
// relaxation and susceptibility values the Bloch engine needs; magnetic
// materials carry a saturation magnetisation, since a ferromagnet in a
// clinical B0 is saturated and its field does not depend on B0 (PHYSICS.md).

#include <string>
#include <vector>

#include "core/json.hpp"

namespace mrnav::sim {

struct Material {
  std::string name;
  double pd = 0.0;          // proton density relative to water [1]; 0: no MR signal
  double t1_s = 1.0;
  double t2_s = 0.1;
  double t2star_s = 0.1;    // <= t2_s; the reversible part 1/T2' = 1/T2* - 1/T2 is spread in frequency
  double chi = 0.0;         // volume susceptibility, SI [1] (water -9.05e-6)
  double ms_A_per_m = 0.0;  // saturation magnetisation [A/m]; 0 for non-magnetic materials

  bool has_signal() const { return pd > 0.0; }
  bool is_ferromagnetic() const { return ms_A_per_m > 0.0; }
};

// The named library: water, agarose, muscle, fat, air, acrylic, chrome_steel,
// iron, ndfeb, ferrofluid. Values and their sources are in material.cpp and docs/simulator.md.
const std::vector<Material>& material_library();
// Throws kInvalidInput naming `where` and listing the known names.
const Material& find_material(const std::string& name, const std::string& where);

// A material given as a name or as an object of explicit properties
// {"pd", "t1_ms", "t2_ms", "t2star_ms", "chi_ppm", "mu0_ms_mT"} (optionally "base": a name to start from).
Material read_material(const json::Json& value, const std::string& where);
json::Json material_to_json(const Material& m);

}  // namespace mrnav::sim
