#pragma once
// Pulseq's shape compression: run-length-encoded differences, as the
// specification and the toolboxes write them.

#include <cstddef>
#include <vector>

namespace mrnav::mri {

// Run-length coding of the first differences, where a value that repeats is followed by the count
// of further repeats. decompress throws std::invalid_argument with a reason when the packed data
// does not give `num_samples` samples.
std::vector<double> decompress_shape(const std::vector<double>& packed, std::size_t num_samples);
// The same coding, differences quantised to 1e-7 of the unit (as the Pulseq toolboxes do).
std::vector<double> compress_shape(const std::vector<double>& samples);

}  // namespace mrnav::mri
