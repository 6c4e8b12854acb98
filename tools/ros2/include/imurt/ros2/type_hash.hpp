// The ROS 2 Jazzy type hashes (REP-2011, RIHS01) of the messages imurtd publishes: rmw_cyclonedds and rmw_fastrtps read
// them from each endpoint's USER_DATA ("typehash=RIHS01_<hex>;") and log a warning for an endpoint without one.
// Computed by tools/ros2/type_hashes.py from the .msg field lists (ros2/common_interfaces, builtin_interfaces); the
// script checks its Imu result against the hash rmw_cyclonedds reports for sensor_msgs/msg/Imu (docs/daemon.md).
#pragma once

#include <string>
#include <string_view>

namespace imurt::ros2 {

inline constexpr std::string_view kImuTypeHash =
    "RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b";
inline constexpr std::string_view kMagneticFieldTypeHash =
    "RIHS01_e80f32f56a20486c9923008fc1a1db07bbb273cbbf6a5b3bfa00835ee00e4dff";
inline constexpr std::string_view kTemperatureTypeHash =
    "RIHS01_72514a14126ab9f8a9abec974c78e5610a367b59db5da355ff1fb982d5bad4b8";
inline constexpr std::string_view kDiagnosticArrayTypeHash =
    "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e";

/// The endpoint USER_DATA the Jazzy rmws parse: "typehash=<hash>;".
inline std::string type_hash_user_data(std::string_view hash) {
  return "typehash=" + std::string(hash) + ";";
}

}  // namespace imurt::ros2
