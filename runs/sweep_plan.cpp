#include "runs/sweep_plan.hpp"

#include <cmath>
#include <numbers>

#include "core/error.hpp"

namespace mrnav::runs {
namespace {

constexpr std::size_t kMaxAxisValues = 10000;
constexpr std::size_t kMaxRepeats = 1000;
constexpr std::size_t kMaxPointerTokens = 32;

[[noreturn]] void fail(const std::string& message) { throw Error(ErrorCode::kInvalidInput, message); }

// RFC 6901 reference tokens: "/a~1b/0" -> {"a/b", "0"}.
std::vector<std::string> pointer_tokens(const std::string& pointer, const std::string& where) {
  if (pointer.empty() || pointer.front() != '/')
    fail(where + ": \"" + pointer + "\" is not a JSON pointer (it starts with /, as \"/scanner/snr\")");
  std::vector<std::string> tokens;
  std::string token;
  for (std::size_t i = 1; i <= pointer.size(); ++i) {
    if (i == pointer.size() || pointer[i] == '/') {
      tokens.push_back(token);
      token.clear();
      if (tokens.size() > kMaxPointerTokens) fail(where + ": \"" + pointer + "\" has more than 32 tokens");
      continue;
    }
    if (pointer[i] != '~') {
      token += pointer[i];
      continue;
    }
    const char next = i + 1 < pointer.size() ? pointer[i + 1] : '\0';
    if (next != '0' && next != '1') fail(where + ": \"" + pointer + "\": ~ must be followed by 0 or 1 (RFC 6901)");
    token += next == '0' ? '~' : '/';
    ++i;
  }
  return tokens;
}

// The element an array token names, which must exist.
std::size_t array_index(const std::string& token, std::size_t size, const std::string& pointer, const std::string& where) {
  const bool digits = !token.empty() && token.size() <= 9 && token.find_first_not_of("0123456789") == std::string::npos &&
                      (token.size() == 1 || token.front() != '0');
  if (!digits) fail(where + ": \"" + pointer + "\": \"" + token + "\" indexes an array (a number is needed)");
  const std::size_t i = std::stoul(token);
  if (i >= size) fail(where + ": \"" + pointer + "\": element " + token + " of an array of " + std::to_string(size));
  return i;
}

// splitmix64 (Steele, Lea, Flood 2014): the draws are the same on every machine and library.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

struct Draw {
  enum class Kind { kUniform, kNormal, kChoice } kind = Kind::kUniform;
  double a = 0, b = 0;
  json::Json choices;
};

Draw read_draw(const json::Json& j, const std::string& where) {
  if (!j.is_object() || j.size() != 1)
    fail(where + ": expected one of {\"uniform\": [lo, hi]}, {\"normal\": [mean, sd]}, {\"choice\": [...]}, got " +
         json::describe_found(j));
  json::ObjectReader r(j, where);
  Draw d;
  if (r.has("choice")) {
    d.kind = Draw::Kind::kChoice;
    d.choices = r.array("choice", kMaxAxisValues);
    if (d.choices.empty()) fail(where + ".choice: an empty list");
  } else if (r.has("uniform") || r.has("normal")) {
    const bool uniform = r.has("uniform");
    const auto ab = r.required<std::array<double, 2>>(uniform ? "uniform" : "normal");
    d.kind = uniform ? Draw::Kind::kUniform : Draw::Kind::kNormal;
    d.a = ab[0], d.b = ab[1];
    if (!std::isfinite(d.a) || !std::isfinite(d.b)) fail(where + ": the bounds must be finite");
    if (uniform && !(d.a <= d.b)) fail(where + ".uniform: lo > hi");
    if (!uniform && !(d.b >= 0)) fail(where + ".normal: the standard deviation must be >= 0");
  }
  r.finish();
  return d;
}

json::Json draw_value(const Draw& d, SplitMix64& rng) {
  switch (d.kind) {
    case Draw::Kind::kUniform:
      return d.a + (d.b - d.a) * rng.uniform();
    case Draw::Kind::kNormal: {  // Box-Muller, u1 in (0, 1]
      const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();
      return d.a + d.b * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
    }
    case Draw::Kind::kChoice:
      return d.choices[std::min<std::size_t>(d.choices.size() - 1, static_cast<std::size_t>(rng.uniform() * d.choices.size()))];
  }
  return nullptr;
}

// The seed a point gives the repeats to start from.
std::uint64_t point_seed(const json::Json& scenario, const SeedKey& key, const std::string& where) {
  const json::Json::json_pointer p(key.pointer);
  if (!scenario.contains(p)) return key.default_value;
  const json::Json& v = scenario.at(p);
  if (!v.is_number_unsigned()) fail(where + ": " + key.pointer + " must be a whole number >= 0, got " + json::describe_found(v));
  return v.get<std::uint64_t>();
}

}  // namespace

void set_at_pointer(json::Json& document, const std::string& pointer, const json::Json& value, const std::string& where) {
  const std::vector<std::string> tokens = pointer_tokens(pointer, where);
  json::Json* node = &document;
  for (std::size_t t = 0; t < tokens.size(); ++t) {
    if (node->is_null()) *node = json::Json::object();  // a missing section: the scenario's reader says if it is one
    if (node->is_array()) {
      node = &(*node)[array_index(tokens[t], node->size(), pointer, where)];
    } else if (node->is_object()) {
      node = &(*node)[tokens[t]];
    } else {
      fail(where + ": \"" + pointer + "\": \"" + tokens[t] + "\" is inside " + json::describe_found(*node) +
           ", not an object or array");
    }
  }
  *node = value;
}

std::string describe_parameters(const std::vector<std::pair<std::string, json::Json>>& parameters) {
  std::string text;
  for (const auto& [key, value] : parameters) text += (text.empty() ? "" : ", ") + key + " = " + value.dump();
  return text.empty() ? "the base scenario" : text;
}

std::string sweep_scenario_name(const json::Json& sweep, const std::string& where) {
  if (!sweep.is_object()) fail(where + ": expected an object, got " + json::describe_found(sweep));
  if (!sweep.contains("scenario")) fail(where + ": missing key \"scenario\"");
  const json::Json& s = sweep.at("scenario");
  if (!s.is_string() || s.get<std::string>().empty())
    fail(where + ".scenario: expected a built-in scenario's name or a file, got " + json::describe_found(s));
  return s.get<std::string>();
}

json::Json SweepPlan::scenario_of(const SweepRun& run) const {
  json::Json s = base;
  for (const auto& [key, value] : run.parameters) set_at_pointer(s, key, value, "sweep");
  set_at_pointer(s, seed_key.pointer, run.seed, "sweep");
  return s;
}

json::Json SweepPlan::identity() const {
  json::Json runs_json = json::Json::array();
  for (const SweepRun& r : runs) {
    json::Json params = json::Json::object();
    for (const auto& [key, value] : r.parameters) params[key] = value;
    runs_json.push_back({{"parameters", params}, {"seed", r.seed}});
  }
  return {{"scenario", scenario}, {"keys", keys}, {"repeats", repeats}, {"runs", runs_json}};
}

SweepPlan plan_sweep(const json::Json& sweep, const std::string& where, const json::Json& base, const SeedKey& seed_key,
                     const SweepLimits& limits) {
  SweepPlan plan;
  plan.scenario = sweep_scenario_name(sweep, where);
  plan.base = base;
  plan.seed_key = seed_key;
  json::ObjectReader r(sweep, where);
  r.required<std::string>("scenario");
  r.optional("repeats", plan.repeats);
  if (plan.repeats < 1 || plan.repeats > kMaxRepeats) fail(where + ".repeats: must be 1 to 1000, got " + std::to_string(plan.repeats));

  // The grid: one axis per pointer, each a non-empty list.
  std::vector<std::pair<std::string, json::Json>> axes;
  if (r.has("grid")) {
    const json::Json& grid = r.child("grid");
    if (!grid.is_object()) fail(where + ".grid: expected an object of pointer: [values], got " + json::describe_found(grid));
    for (const auto& [key, values] : grid.items()) {
      const std::string at = where + ".grid[\"" + key + "\"]";
      pointer_tokens(key, at);
      if (!values.is_array() || values.empty()) fail(at + ": expected a non-empty list of values, got " + json::describe_found(values));
      if (values.size() > kMaxAxisValues) fail(at + ": more than 10000 values");
      axes.emplace_back(key, values);
    }
  }

  // The random part: `samples` draws of every key.
  std::size_t samples = 0;
  std::uint64_t seed = 1;
  std::vector<std::pair<std::string, Draw>> draws;
  if (r.has("random")) {
    const std::string at = r.child_where("random");
    json::ObjectReader rr(r.child("random"), at);
    rr.optional("samples", samples);
    rr.optional("seed", seed);
    if (rr.has("draws")) {
      const json::Json& d = rr.child("draws");
      if (!d.is_object()) fail(at + ".draws: expected an object of pointer: draw, got " + json::describe_found(d));
      for (const auto& [key, draw] : d.items()) {
        const std::string dat = at + ".draws[\"" + key + "\"]";
        pointer_tokens(key, dat);
        for (const auto& axis : axes)
          if (axis.first == key) fail(dat + ": the key is in the grid too");
        draws.emplace_back(key, read_draw(draw, dat));
      }
    }
    rr.finish();
    if (samples > 0 && draws.empty()) fail(at + ": " + std::to_string(samples) + " samples of no draws");
    if (samples == 0 && !draws.empty()) fail(at + ".samples: draws are given but no samples (set samples >= 1)");
  }
  r.finish();

  for (const auto& a : axes) plan.keys.push_back(a.first);
  plan.grid_keys = plan.keys.size();
  for (const auto& d : draws) plan.keys.push_back(d.first);
  double points = std::max<std::size_t>(samples, 1);
  for (const auto& a : axes) points *= static_cast<double>(a.second.size());
  if (points * static_cast<double>(plan.repeats) > static_cast<double>(limits.max_runs))
    fail(where + ": " + std::to_string(static_cast<long long>(points * plan.repeats)) + " runs, more than the limit of " +
         std::to_string(limits.max_runs));
  plan.points = static_cast<std::size_t>(points);

  for (std::size_t p = 0; p < plan.points; ++p) {
    std::vector<std::pair<std::string, json::Json>> parameters;
    // The grid's mixed-radix digits of p / samples, the last axis fastest.
    std::size_t rest = p / std::max<std::size_t>(samples, 1);
    std::vector<std::size_t> digit(axes.size());
    for (std::size_t a = axes.size(); a-- > 0;) {
      digit[a] = rest % axes[a].second.size();
      rest /= axes[a].second.size();
    }
    for (std::size_t a = 0; a < axes.size(); ++a) parameters.emplace_back(axes[a].first, axes[a].second[digit[a]]);
    if (samples > 0) {
      SplitMix64 rng{seed ^ (0xD1B54A32D192ED03ull * (p % samples + 1))};
      for (const auto& [key, draw] : draws) parameters.emplace_back(key, draw_value(draw, rng));
    }
    json::Json point = base;
    for (const auto& [key, value] : parameters) set_at_pointer(point, key, value, where);
    const std::uint64_t first_seed = point_seed(point, seed_key, where);
    for (std::size_t rep = 0; rep < plan.repeats; ++rep) {
      SweepRun run;
      run.index = plan.runs.size();
      run.point = p;
      run.repeat = rep;
      run.parameters = parameters;
      run.seed = first_seed + rep;
      plan.runs.push_back(std::move(run));
    }
  }
  return plan;
}

}  // namespace mrnav::runs
