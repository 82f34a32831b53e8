#pragma once
// Pulseq .seq writer: version 1.5.0 by default (it stores everything the
// model holds: RF centre and use, gradient first/last, ppm offsets), or
// 1.4.2 for older interpreters (first/last and RF centre are then implied, as
// the 1.4 readers derive them). Events and shapes are de-duplicated, shapes
// run-length compressed when that is shorter, and an md5 [SIGNATURE] is
// appended as the specification describes. Numbers are printed with 12
// significant digits (times in us rounded to 1e-6 us), shapes with 9 after the
// 1e-7 quantisation of compress_shape().
//
// Refused (mrnav::Error kInvalidInput naming the block): durations off the
// block raster, an RF or gradient whose own raster differs from the
// sequence's without a time shape, shapes of unequal lengths, empty shapes.

#include <filesystem>
#include <string>

#include "mri/sequence.hpp"

namespace mrnav::mri {

struct PulseqWriteOptions {
  int version_minor = 5;  // 5: 1.5.0; 4: 1.4.2
};

std::string write_pulseq_text(const Sequence& sequence, const PulseqWriteOptions& options = {});
// Written under a temporary name and renamed into place (nothing half-written).
void write_pulseq(const Sequence& sequence, const std::filesystem::path& file, const PulseqWriteOptions& options = {});

}  // namespace mrnav::mri
