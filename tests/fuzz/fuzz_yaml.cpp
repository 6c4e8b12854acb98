// YAML the user writes: a calibration file (IMURT_FUZZ_YAML 0, through load_calibration_file + to_imu_calibration)
// or a simulator configuration (1, apply_yaml + validate). Bad files are refused with a message, never a crash.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"

#ifndef IMURT_FUZZ_YAML
#error "IMURT_FUZZ_YAML: 0 calibration file, 1 simulator configuration"
#endif

#if IMURT_FUZZ_YAML == 0
#include "imurt/calib_file/calib_file.hpp"
#else
#include "imurt/sim/config.hpp"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace imurt;
#if IMURT_FUZZ_YAML == 0
  const std::string path = fuzz::write_input(data, size, ".yaml");
  const auto file = calib_file::load_calibration_file(path);
  if (!file) {
    if (file.error().message.empty()) __builtin_trap();
    return 0;
  }
  const auto cal = calib_file::to_imu_calibration(*file);
  if (!cal && cal.error().message.empty()) __builtin_trap();
#else
  sim::SimConfig cfg;
  const Status s = sim::apply_yaml(std::string(reinterpret_cast<const char*>(data), size), cfg, "fuzz");
  if (!s && s.error().message.empty()) __builtin_trap();
  if (s) (void)sim::validate(cfg);
#endif
  return 0;
}
