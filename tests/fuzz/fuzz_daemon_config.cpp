// imurtd's YAML configuration (imurtd --config / --check-config): any text is either a configuration that passed
// validation or an error with a message, never a crash.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "imurt/daemon/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto cfg = imurt::daemon::parse_config(text, "fuzz.yaml");
  if (!cfg) {
    if (cfg.error().message.empty()) std::abort();  // an error always says what
    return 0;
  }
  if (cfg->imus.empty()) std::abort();  // a valid configuration has at least one IMU
  return 0;
}
