// Which device a stream, a capture or a calibration belongs to: the one identity type of the project. Read from the
// device by the session's handshake (LPBUS GET_SENSOR_MODEL / GET_FIRMWARE_INFO / GET_SERIAL_NUMBER /
// GET_FILTER_VERSION), written into capture headers and calibration files. Empty strings when unknown.
// Control-path type (holds strings): never copied on the real-time path.
#pragma once

#include <string>

namespace imurt {

struct DeviceIdentity {
  std::string model;           ///< e.g. "LPMS-IG1-RS232"
  std::string firmware;        ///< e.g. "2.5.3"
  std::string serial;          ///< the device's serial number
  std::string filter_version;  ///< sensor-fusion filter version (not stored in captures or calibration files)

  [[nodiscard]] bool empty() const noexcept { return model.empty() && firmware.empty() && serial.empty(); }
  /// "model serial" (or whichever is known; empty when nothing is): the daemon's hardware_id.
  [[nodiscard]] std::string hardware_id() const {
    if (serial.empty()) return model;
    return model.empty() ? serial : model + " " + serial;
  }
};

}  // namespace imurt
