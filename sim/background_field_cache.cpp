#include "sim/background_field_cache.hpp"

#include <atomic>
#include <deque>
#include <mutex>
#include <utility>

namespace mrnav::sim {
namespace {

constexpr std::size_t kMaxBytes = std::size_t{256} << 20;

bool same_geometry(const VolumeGeometry& a, const VolumeGeometry& b) {
  return a.dims == b.dims && a.spacing_m == b.spacing_m && a.origin_m == b.origin_m && a.direction == b.direction;
}

bool same_inputs(const BackgroundFieldInputs& a, const BackgroundFieldInputs& b) {
  return a.b0_T == b.b0_T && a.linear_shim == b.linear_shim && same_geometry(a.chi.geometry(), b.chi.geometry()) &&
         a.chi.voxels() == b.chi.voxels() && a.has_signal == b.has_signal;
}

std::size_t bytes_of(const BackgroundFieldInputs& in, const Volume<double>& field) {
  return (in.chi.voxels().size() + field.voxels().size()) * sizeof(double) + in.has_signal.size();
}

struct Cache {
  std::mutex mutex;
  std::deque<std::pair<BackgroundFieldInputs, Volume<double>>> entries;  // the newest first
  std::size_t bytes = 0;
  std::atomic<std::size_t> computations{0};
};

Cache& cache() {
  static Cache c;
  return c;
}

}  // namespace

Volume<double> background_field(BackgroundFieldInputs inputs, const std::function<Volume<double>(const BackgroundFieldInputs&)>& compute) {
  Cache& c = cache();
  {
    std::lock_guard<std::mutex> lock(c.mutex);
    for (const auto& [kept, field] : c.entries)
      if (same_inputs(kept, inputs)) return field;
  }
  Volume<double> field = compute(inputs);
  ++c.computations;
  const std::size_t bytes = bytes_of(inputs, field);
  if (bytes > kMaxBytes) return field;
  std::lock_guard<std::mutex> lock(c.mutex);
  c.entries.emplace_front(std::move(inputs), field);
  c.bytes += bytes;
  while (c.bytes > kMaxBytes) {
    c.bytes -= bytes_of(c.entries.back().first, c.entries.back().second);
    c.entries.pop_back();
  }
  return field;
}

std::size_t background_field_computations() { return cache().computations.load(); }

}  // namespace mrnav::sim
