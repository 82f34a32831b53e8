#pragma once
// Pulseq .seq reader for file format versions 1.2 to 1.5 (specification at
// pulseq.github.io). The column layouts differ per version:
//   v1.2/1.3: [BLOCKS] "num delay_id rf gx gy gz adc [ext]" with the delays in a legacy [DELAYS]
//             table and block durations implied by the longest event; RF lines without time_id;
//             shapes always run-length-compressed differences.
//   v1.4:     [BLOCKS] "num dur rf gx gy gz adc ext" (dur in BlockDurationRaster units);
//             RF "id amp mag_id phase_id time_id delay freq phase"; [GRADIENTS] with time_id.
//   v1.5:     RF adds center, freq_ppm, phase_ppm and use; ADC adds freq_ppm, phase_ppm and
//             phase_id; [GRADIENTS] stores first/last.
// For v1.2 to 1.4 arbitrary gradients, first/last are derived as the Pulseq MATLAB and pypulseq
// readers do (see docs/pulseq.md). [SIGNATURE] md5 is checked; a mismatch is a warning.
// Every error is mrnav::Error(kInvalidInput, "FILE:LINE: what"), kNotFound for a missing file.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "mri/pulseq_shape.hpp"  // decompress_shape, compress_shape
#include "mri/sequence.hpp"

namespace mrnav::mri {

struct PulseqReadReport {
  std::vector<std::string> warnings;  // also logged as warnings
  bool has_signature = false;
  bool signature_matches = false;     // md5 as the specification says (newline before [SIGNATURE] excluded)
  bool signature_needed_newline = false;  // matched only with that newline included (JEMRIS 2.9.0 and older)
};

Sequence read_pulseq(const std::filesystem::path& file, PulseqReadReport* report = nullptr);
// `where` names the text in messages (a file name).
Sequence read_pulseq_text(std::string_view text, const std::string& where, PulseqReadReport* report = nullptr);

}  // namespace mrnav::mri
