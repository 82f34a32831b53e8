#include "mri/sequence_kind.hpp"

#include "core/error.hpp"

namespace mrnav::mri {

const std::vector<SequenceKindInfo>& sequence_kinds() {
  static const std::vector<SequenceKindInfo> kinds{
      {SequenceKind::kGradientEcho, "gre", build_gre, false, 0.010, 0.100, 30.0, true, true,
       "2D or 3D spoiled gradient echo (FLASH), RF spoiling"},
      {SequenceKind::kSpinEcho, "se", build_spin_echo, true, 0.020, 0.500, 0.0, true, false, "2D spin echo, one echo per TR"},
      {SequenceKind::kSingleShotFastSpinEcho, "ssfse", build_ssfse, true, 0.0, 0.0, 0.0, true, false,
       "2D single-shot fast spin echo (HASTE-like, CPMG), one phase line per echo"},
      {SequenceKind::kBalancedSsfp, "bssfp", build_bssfp, false, 0.0, 0.0, 0.0, false, false,
       "2D or 3D balanced SSFP (TrueFISP), alpha/2 preparation"},
  };
  return kinds;
}

const SequenceKindInfo* find_sequence_kind(std::string_view name) {
  for (const SequenceKindInfo& k : sequence_kinds())
    if (k.name == name) return &k;
  return nullptr;
}

const SequenceKindInfo& sequence_kind(SequenceKind kind) {
  for (const SequenceKindInfo& k : sequence_kinds())
    if (k.kind == kind) return k;
  throw Error(ErrorCode::kInternal, "sequence kinds: a SequenceKind without its row");
}

std::string sequence_kind_choices() {
  const auto& kinds = sequence_kinds();
  std::string s;
  for (std::size_t i = 0; i < kinds.size(); ++i) s += (i == 0 ? "" : i + 1 == kinds.size() ? " or " : ", ") + kinds[i].name;
  return s;
}

const SequenceKindInfo& sequence_kind(std::string_view name, std::string_view what, std::string_view suffix) {
  if (const SequenceKindInfo* k = find_sequence_kind(name)) return *k;
  throw Error(ErrorCode::kInvalidInput,
              std::string(what) + " \"" + std::string(name) + "\": expected " + sequence_kind_choices() + std::string(suffix));
}

}  // namespace mrnav::mri
