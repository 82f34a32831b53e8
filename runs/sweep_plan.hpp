#pragma once
// A sweep (`mrnav sweep SWEEP.json`): a base scenario and the axes along which
// its runs differ, expanded into the list of runs before any starts. The keys
// of the scenario are addressed by JSON pointer (RFC 6901); the plan knows
// nothing of what they mean (the caller validates each run's scenario).
//
//   {"scenario": "parcours",
//    "grid": {"/scanner/snr": [20, 40]},                        product of the lists
//    "random": {"samples": 8, "seed": 1,
//               "draws": {"/navigator/duty_cycle": {"uniform": [0.3, 0.5]}}},
//    "repeats": 2}                                              runs per point, noise seeds s, s+1, ...
//
// Points are the grid's product (pointers in sorted order, the last varying
// fastest), times the random samples when there are any; run k is point
// k / repeats, repeat k % repeats. Draws come from splitmix64 seeded by
// `seed` and the sample's number, so a point's values do not depend on how
// many samples there are, nor on the standard library's distributions.

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/json.hpp"

namespace mrnav::runs {

struct SweepRun {
  std::size_t index = 0, point = 0, repeat = 0;
  // The swept values of this run, in the plan's key order (grid keys, then drawn keys).
  std::vector<std::pair<std::string, json::Json>> parameters;
  std::uint64_t seed = 0;  // the value written at the plan's seed pointer
};

// The key the repeats vary, and its value where the base does not give one.
struct SeedKey {
  std::string pointer;
  std::uint64_t default_value = 1;
};

struct SweepPlan {
  std::string scenario;           // as the sweep names it: a built-in name or a path
  std::vector<std::string> keys;  // every swept pointer, grid first
  std::size_t grid_keys = 0;      // keys[0, grid_keys) are the grid's, the rest drawn
  std::size_t points = 0, repeats = 1;
  std::vector<SweepRun> runs;
  json::Json base;
  SeedKey seed_key;

  // The base with the run's parameters and seed applied (made on demand: a sweep may hold many).
  json::Json scenario_of(const SweepRun& run) const;

  // What a resumed sweep must match: the keys, and each run's parameters and seed.
  json::Json identity() const;
};

struct SweepLimits {
  std::size_t max_runs = 20000;
};

// The sweep file's "scenario" value (read first: the caller resolves it to the base).
std::string sweep_scenario_name(const json::Json& sweep, const std::string& where);

// Expands the sweep. `base` is the base scenario's JSON; the repeats vary the seed key from the
// value the point gives it. Errors are mrnav::Error(kInvalidInput) naming
// `where` and the key: unknown keys of the sweep, a pointer that is not one, an array index the
// base does not have, an empty list, a draw that is not one of uniform/normal/choice.
SweepPlan plan_sweep(const json::Json& sweep, const std::string& where, const json::Json& base,
                     const SeedKey& seed_key, const SweepLimits& limits = {});

// `document` with `value` at `pointer`; missing object keys on the way are created, array
// elements must exist. Throws mrnav::Error(kInvalidInput) naming `where` and the pointer.
void set_at_pointer(json::Json& document, const std::string& pointer, const json::Json& value, const std::string& where);

// "/scanner/snr = 20, /navigator/duty_cycle = 0.42": a run's parameters, for messages and tables.
std::string describe_parameters(const std::vector<std::pair<std::string, json::Json>>& parameters);

}  // namespace mrnav::runs
