#pragma once
// Reads an Oxford ground-truth homography file (H1to2p ...: 3 rows of 3 numbers).

#include <Eigen/Core>
#include <filesystem>
#include <fstream>

namespace mrnav::reg::testing_support {

inline Eigen::Matrix3d read_oxford_homography(const std::filesystem::path& path) {
  std::ifstream in(path);
  Eigen::Matrix3d h;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) in >> h(r, c);
  return h;
}

}  // namespace mrnav::reg::testing_support
