#pragma once
// The samples of an RF shape, shared by every block that plays the same
// pulse: a 3D GRE plays one excitation in each of its 10^4-10^5 TRs, and a
// copy per block held 100 KB per TR (issue 28: 1.5 GB for 128x128x64). Copies
// share one array; the first write to a shared one copies it (copy on
// write), so a block's pulse is still a value. Reads look like a
// const std::vector<double>.

#include <cstddef>
#include <initializer_list>
#include <memory>
#include <vector>

namespace mrnav::mri {

class SharedSamples {
 public:
  SharedSamples() = default;
  SharedSamples(std::vector<double> values) : data_(std::make_shared<std::vector<double>>(std::move(values))) {}  // NOLINT: implicit, as the vector it replaces
  SharedSamples(std::initializer_list<double> values) : SharedSamples(std::vector<double>(values)) {}
  SharedSamples& operator=(std::vector<double> values) {
    data_ = std::make_shared<std::vector<double>>(std::move(values));
    return *this;
  }
  SharedSamples& operator=(std::initializer_list<double> values) { return *this = std::vector<double>(values); }

  const std::vector<double>& values() const { return data_ ? *data_ : empty_values(); }
  operator const std::vector<double>&() const { return values(); }  // NOLINT: reads as the vector
  std::size_t size() const { return values().size(); }
  bool empty() const { return values().empty(); }
  const double* data() const { return values().data(); }
  const double& operator[](std::size_t i) const { return values()[i]; }
  const double& front() const { return values().front(); }
  const double& back() const { return values().back(); }
  std::vector<double>::const_iterator begin() const { return values().begin(); }
  std::vector<double>::const_iterator end() const { return values().end(); }
  bool operator==(const SharedSamples& other) const { return values() == other.values(); }

  // Writes: this pulse's own array first (a copy when another pulse shares it). No non-const
  // operator[]: a read through a non-const pulse would copy a shared array.
  void set(std::size_t i, double v) { own()[i] = v; }
  void push_back(double v) { own().push_back(v); }
  void resize(std::size_t n) { own().resize(n); }
  void assign(std::size_t n, double v) { own().assign(n, v); }
  void reserve(std::size_t n) { own().reserve(n); }
  void clear() { data_.reset(); }

  // Whether two pulses hold one array (for tests of the sharing).
  bool shares_with(const SharedSamples& other) const { return data_ && data_ == other.data_; }

 private:
  static const std::vector<double>& empty_values() {
    static const std::vector<double> none;
    return none;
  }
  std::vector<double>& own() {
    if (!data_)
      data_ = std::make_shared<std::vector<double>>();
    else if (data_.use_count() > 1)
      data_ = std::make_shared<std::vector<double>>(*data_);
    return *data_;
  }

  std::shared_ptr<std::vector<double>> data_;  // null: no samples
};

}  // namespace mrnav::mri
