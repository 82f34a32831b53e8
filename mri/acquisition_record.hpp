#pragma once
// The acquisition as played, in the DICOM attributes a scanner writes for it
// (ScanningSequence, SequenceVariant, MRAcquisitionType, EchoTrainLength,
// TE/TR/flip, bandwidth, phase-encoding direction): one place for every
// series mrnav writes (scan, simulate, navigate).

#include <string>

#include "mri/dicom_frame.hpp"
#include "mri/sequence_builders.hpp"

namespace mrnav::mri {

// Fills `meta` for a sequence of mrnav's builders ("gre", "se", "ssfse",
// "bssfp") as built; `repetition_s` is the TR as played (the loop adds its
// propulsion lobe to each TR). The image's readout runs along its rows, as
// mri/cartesian_recon puts it: InPlanePhaseEncodingDirection COL.
void record_acquisition(const std::string& sequence_name, const BuiltSequence& built, double repetition_s, DicomMetadata& meta);

}  // namespace mrnav::mri
