#pragma once
// Raw data: the complex ADC samples of an acquisition with their time stamps,
// one Readout per ADC event in acquisition order. This is what a scanner (or
// the simulator) delivers to reconstruction. CSV layout shared with the JEMRIS
// reference runs: readout_index,sample_index,time_s,real,imag.

#include <complex>
#include <cstddef>
#include <filesystem>
#include <vector>

namespace mrnav::mri {

struct Readout {
  std::size_t block_index = 0;  // the sequence block holding the ADC
  std::vector<double> time_s;   // absolute time of each sample from the sequence start
  std::vector<std::complex<double>> samples;
};

struct RawData {
  std::vector<Readout> readouts;

  std::size_t sample_count() const;
  // All samples, readout after readout (the order of the CSV rows).
  std::vector<std::complex<double>> flattened() const;
};

void write_raw_csv(const RawData& raw, const std::filesystem::path& path);
RawData read_raw_csv(const std::filesystem::path& path);

// Normalised root-mean-square error ||a - b|| / ||b|| over all samples; sizes must match.
double nrmse(const RawData& a, const RawData& b);

}  // namespace mrnav::mri
