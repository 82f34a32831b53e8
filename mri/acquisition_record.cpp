#include "mri/acquisition_record.hpp"

#include "mri/sequence_kind.hpp"

namespace mrnav::mri {

void record_acquisition(const std::string& sequence_name, const BuiltSequence& built, double repetition_s, DicomMetadata& meta) {
  const SequenceKindInfo* kind = find_sequence_kind(sequence_name);
  // Research mode (RM) for anything else: `mrnav localize` reads the class from these tags.
  meta.scanning_sequence = !kind ? "RM" : kind->spin_echo ? "SE" : "GR";
  meta.echo_pulse_sequence = !kind ? "" : kind->spin_echo ? "SPIN" : "GRADIENT";
  meta.sequence_variant = built.sequence_variant;
  meta.sequence_name = sequence_name;
  meta.acquisition_type = built.encoding.is_3d() ? "3D" : "2D";
  meta.echo_train_length = static_cast<int>(built.echo_train_length);
  meta.echo_time_s = built.te_s;
  meta.repetition_time_s = repetition_s;
  meta.flip_angle_rad = built.flip_rad;
  meta.pixel_bandwidth_Hz_per_pixel = built.bandwidth_Hz_per_px;
  meta.phase_encoding_direction = "COL";
}

}  // namespace mrnav::mri
