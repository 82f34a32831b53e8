#pragma once
// Descriptor matching (thesis 5.1.5): nearest neighbour in descriptor space,
// exact (brute force) or approximate (FLANN kd-trees), with Lowe's distance
// ratio test and an optional mutual-best check.

#include <vector>

#include "register/descriptors.hpp"

namespace mrnav::reg {

enum class MatchMethod { kExact, kFlann };

struct MatchOptions {
  MatchMethod method = MatchMethod::kExact;
  // Keep a match when d(best) < ratio * d(second best); 1 disables the test.
  double ratio = 0.8;
  // Keep a match only when the target feature is also the base feature's nearest neighbour.
  bool mutual = false;
};

struct Match {
  int base = 0;    // row in the base descriptors / index in the base features
  int target = 0;  // row in the target descriptors
  float distance = 0.0f;
  float ratio = 0.0f;  // d(best) / d(second best)
};

// For every target descriptor its nearest base descriptor, filtered as the options say.
std::vector<Match> match_descriptors(const DescriptorMatrix& base, const DescriptorMatrix& target, const MatchOptions& options = {});

}  // namespace mrnav::reg
