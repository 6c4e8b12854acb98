// IG1-CAN composition (can_pipeline.hpp).
#include "imurt/pipeline/can_pipeline.hpp"

namespace imurt::pipeline {

corrector::WireScales wire_scales(const can::CanConfig& cfg) noexcept {
  const can::FedScales f = can::fed_scales(cfg);
  const can::Scales16 d = can::default_scales16(cfg.gyro_unit);
  return corrector::WireScales::lpbus(f.acc > 0 ? f.acc : d[lpbus::kAccRaw], f.gyr > 0 ? f.gyr : d[lpbus::kGyrIRaw],
                                      f.radians);
}

}  // namespace imurt::pipeline
