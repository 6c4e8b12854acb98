// A calibration with every term away from identity (skew, scale, bias on both triads): what the corrector tests and
// benchmarks feed through the arithmetic.
#pragma once

#include "imurt/corrector/model.hpp"

namespace imurt::test {

inline corrector::ImuCalibration full_calibration() {
  corrector::ImuCalibration cal;
  cal.acc.T << 1, -0.0123, 0.0045, 0, 1, 0.0078, 0, 0, 1;
  cal.acc.K << 1.0021, 0.9987, 1.0105;
  cal.acc.b << 0.0625, -0.125, 0.2;
  cal.gyr.T << 1, 0.004, -0.003, 0.002, 1, 0.001, -0.005, 0.006, 1;
  cal.gyr.K << 0.999, 1.001, 1.0003;
  cal.gyr.b << 0.01, -0.02, 0.005;
  return cal;
}

}  // namespace imurt::test
