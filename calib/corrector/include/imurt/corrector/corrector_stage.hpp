// The real-time loop's stage: the float corrector, or the fixed-point corrector for 16-bit wire data, chosen at
// start-up (`imurt stream --corrector float|fixed`). One branch per sample; both paths are noexcept and allocate
// nothing. Samples without 16-bit counts go through the float path even in fixed mode (FixedCorrector's own rule).
#pragma once

#include "imurt/corrector/fixed_corrector.hpp"
#include "imurt/corrector/model.hpp"

namespace imurt::corrector {

enum class CorrectorKind { kFloat, kFixed };

struct CorrectorStage {
  CorrectorKind kind = CorrectorKind::kFloat;
  FloatCorrector flt;
  FixedCorrector fix;

  CorrectorStage() = default;
  CorrectorStage(const ImuCalibration& cal, CorrectorKind k, const WireScales& scales) noexcept
      : kind(k), flt(cal), fix(cal, scales) {}

  void operator()(ImuSample& s) const noexcept {
    if (kind == CorrectorKind::kFixed) {
      fix(s);
    } else {
      flt(s);
    }
  }
};

}  // namespace imurt::corrector
