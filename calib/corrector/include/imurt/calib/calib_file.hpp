// The calibration file (YAML) and imu_tk's .calib text format. Format: docs/formats.md.
#pragma once

#include <optional>
#include <string>

#include "imurt/calib/model.hpp"

namespace imurt::calib {

/// Loads and validates a calibration YAML file. On failure returns nullopt and an error naming the file and the
/// field and what was expected (wrong sizes, singular T K, NaN, unknown units...). Never throws.
std::optional<ImuCalibration> load_calibration(const std::string& path, std::string& error);

}  // namespace imurt::calib
