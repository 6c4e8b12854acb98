// The accepted range of every numeric simulator setting: one table for the YAML keys (config.cpp's checks, which
// name the key, its line and the range) and the `imurt sim` flags that set them (checked at parse time, naming the
// flag). docs/simulator.md, "YAML reference", lists them.
#pragma once

#include "imurt/text/format.hpp"

namespace imurt::sim::limits {

using text::NumberRange;

inline constexpr NumberRange kRateHz{0.1, 10000, "a rate in Hz"};
inline constexpr NumberRange kDurationS{0, 1e7, "seconds"};  ///< duration_s: also -1, the profile's length
inline constexpr NumberRange kGravity{9.7, 9.9, "a site gravity in m/s^2"};
inline constexpr NumberRange kPeriodS{1e-3, 1e5, "seconds"};  ///< holds, rotations, moves, spins, ramps
inline constexpr NumberRange kRestS{0, 1e5, "seconds"};       ///< initial_static_s, rest_s
inline constexpr NumberRange kFaceCycles{1, 1000, "a cycle count"};
inline constexpr NumberRange kPoses{1, 10000, "a pose count"};
inline constexpr NumberRange kTurntableRate{-35, 35, "a rate in rad/s (2000 deg/s)"};
inline constexpr NumberRange kNoise{0, 1, "a density in SI units"};  ///< noise_density, random_walk
inline constexpr NumberRange kQuantization{0, 1, "an LSB in SI units"};
inline constexpr NumberRange kBiasInstability{0, 1, "a bias instability in SI units"};
inline constexpr NumberRange kCorrelationS{1e-3, 1e7, "a correlation time in s"};
inline constexpr NumberRange kScale{1e-3, 1e3, "a scale magnitude"};  ///< |K|
inline constexpr NumberRange kBias{-1e3, 1e3, "a bias in SI units"};
inline constexpr NumberRange kMisalignment{-1, 1, "an off-diagonal term"};
inline constexpr NumberRange kTempCoeff{-10, 10, "a drift per degC in SI units"};
inline constexpr NumberRange kTemperatureC{-100, 200, "a temperature in degC"};
inline constexpr NumberRange kTimeConstantS{1e-3, 1e7, "seconds"};
inline constexpr NumberRange kGyrScale16{1, 1e5, "a 16-bit scale"};
inline constexpr NumberRange kValidRate{1, 10000, "a rate in Hz"};
inline constexpr NumberRange kGyrCalibrationS{0.01, 3600, "seconds"};
inline constexpr NumberRange kProbability{0, 1, "a probability"};
inline constexpr NumberRange kFaultTimeS{0, 1e6, "seconds"};  ///< garbage_every_s, stall*, disconnect/reappear
inline constexpr NumberRange kGarbageBytes{1, 4096, "a byte count"};
inline constexpr NumberRange kClockDriftPpm{-1e5, 1e5, "a drift in ppm"};
inline constexpr NumberRange kStartTicks{0, 4294967295.0, "a 32-bit counter value"};

}  // namespace imurt::sim::limits
