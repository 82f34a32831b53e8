#include "mri/raw_data.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>

#include "core/error.hpp"
#include "core/staged_output.hpp"

namespace mrnav::mri {

std::size_t RawData::sample_count() const {
  std::size_t n = 0;
  for (const Readout& r : readouts) n += r.samples.size();
  return n;
}

std::vector<std::complex<double>> RawData::flattened() const {
  std::vector<std::complex<double>> all;
  all.reserve(sample_count());
  for (const Readout& r : readouts) all.insert(all.end(), r.samples.begin(), r.samples.end());
  return all;
}

void write_raw_csv(const RawData& raw, const std::filesystem::path& path) {
  StagedPath staged(path, StagedPath::Kind::kFile);
  {
    std::ofstream out(staged.staging());
    if (!out) throw Error(ErrorCode::kUnavailable, path.string() + ": cannot open for writing");
    out << "readout_index,sample_index,time_s,real,imag\n" << std::setprecision(17);
    for (std::size_t r = 0; r < raw.readouts.size(); ++r) {
      const Readout& ro = raw.readouts[r];
      for (std::size_t s = 0; s < ro.samples.size(); ++s)
        out << r << ',' << s << ',' << ro.time_s[s] << ',' << ro.samples[s].real() << ',' << ro.samples[s].imag() << '\n';
    }
    if (!out) throw Error(ErrorCode::kUnavailable, path.string() + ": write failed");
  }
  staged.commit();
}

RawData read_raw_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorCode::kNotFound, path.string() + ": cannot open");
  std::string line;
  std::getline(in, line);
  if (line.rfind("readout_index,sample_index,time_s,real,imag", 0) != 0)
    throw Error(ErrorCode::kInvalidInput, path.string() + ":1: expected the header readout_index,sample_index,time_s,real,imag");
  RawData raw;
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::istringstream ss(line);
    long r = -1, s = -1;
    double t = 0, re = 0, im = 0;
    char c1 = 0, c2 = 0, c3 = 0, c4 = 0;
    if (!(ss >> r >> c1 >> s >> c2 >> t >> c3 >> re >> c4 >> im) || c1 != ',' || c2 != ',' || c3 != ',' || c4 != ',' || r < 0 || s < 0)
      throw Error(ErrorCode::kInvalidInput, path.string() + ":" + std::to_string(line_no) + ": malformed row");
    if (static_cast<std::size_t>(r) >= raw.readouts.size()) raw.readouts.resize(r + 1);
    Readout& ro = raw.readouts[r];
    if (static_cast<std::size_t>(s) != ro.samples.size())
      throw Error(ErrorCode::kInvalidInput, path.string() + ":" + std::to_string(line_no) + ": samples out of order");
    ro.time_s.push_back(t);
    ro.samples.emplace_back(re, im);
  }
  return raw;
}

double nrmse(const RawData& a, const RawData& b) {
  const auto x = a.flattened(), y = b.flattened();
  if (x.size() != y.size() || x.empty())
    throw Error(ErrorCode::kInvalidInput, "nrmse: the signals have different sample counts (" + std::to_string(x.size()) +
                                              " vs " + std::to_string(y.size()) + ")");
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    num += std::norm(x[i] - y[i]);
    den += std::norm(y[i]);
  }
  return std::sqrt(num / den);
}

}  // namespace mrnav::mri
