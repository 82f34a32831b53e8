#pragma once
// The sequence types of mrnav's builders as one table: the name users and
// DICOM's SequenceName know, the builder, the contrast class DICOM records,
// and the defaults a scan takes. A new sequence type is a new row here (and
// a case in every switch over SequenceKind, which the compiler asks for).

#include <string>
#include <string_view>
#include <vector>

#include "mri/sequence_builders.hpp"

namespace mrnav::mri {

enum class SequenceKind { kGradientEcho, kSpinEcho, kSingleShotFastSpinEcho, kBalancedSsfp };

struct SequenceKindInfo {
  SequenceKind kind;
  std::string name;  // "gre" | "se" | "ssfse" | "bssfp": the CLI's --sequence, DICOM SequenceName
  BuiltSequence (*build)(const SequenceParams& params);
  bool spin_echo;  // DICOM ScanningSequence SE, EchoPulseSequence SPIN (else GR, GRADIENT)
  // `mrnav scan`'s defaults where the flag is not given (0: the builder's own minimum or flip), those of
  // the thesis' experiments: GRE TE 10 / TR 100 ms 30 deg, SE TE 20 / TR 500 ms.
  double default_te_s, default_tr_s, default_flip_deg;
  // --spoiling auto: the ideally spoiled steady state (bSSFP is balanced, unspoiled); the fast model
  // images each kind in just this state.
  bool ideally_spoiled;
  // Ideally spoiled, spins stay on the lattice by default (no jitter): the spoiled GRE's signal has no
  // intravoxel dephasing across crushers to resolve.
  bool lattice_spins;
  std::string doc;
};

// Every kind, in the order the CLI lists them.
const std::vector<SequenceKindInfo>& sequence_kinds();
// nullptr when no builder has that name (a .seq file, a vendor's name).
const SequenceKindInfo* find_sequence_kind(std::string_view name);
// Throws kInvalidInput: "`what` \"name\": expected gre, se, ssfse or bssfp`suffix`".
const SequenceKindInfo& sequence_kind(std::string_view name, std::string_view what = "sequence", std::string_view suffix = "");
// The row of a kind.
const SequenceKindInfo& sequence_kind(SequenceKind kind);
// "gre, se, ssfse or bssfp".
std::string sequence_kind_choices();

}  // namespace mrnav::mri
