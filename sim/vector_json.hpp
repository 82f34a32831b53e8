#pragma once
// Three-component vectors in the sim configs' JSON: [x, y, z] in the key's unit, scaled to SI.

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/json.hpp"

namespace mrnav::sim {

// Throws kInvalidInput "<where>.<key>: expected three finite numbers [x, y, z]".
inline Eigen::Vector3d read_vec3(json::ObjectReader& r, const std::string& key, const std::string& where, double scale) {
  const std::vector<double> v = r.required<std::vector<double>>(key);
  if (v.size() != 3 || !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
    throw Error(ErrorCode::kInvalidInput, where + "." + key + ": expected three finite numbers [x, y, z]");
  return Eigen::Vector3d(v[0], v[1], v[2]) * scale;
}

inline json::Json vec3_json(const Eigen::Vector3d& v, double scale) {
  return json::Json::array({v.x() * scale, v.y() * scale, v.z() * scale});
}

}  // namespace mrnav::sim
