// PLACEHOLDER: to be replaced by its owner in this session.
#include "commands.hpp"

namespace imurt::cli {
void register_calib(CLI::App& app) {
  auto* calib = app.add_subcommand("calib", "(not built yet)");
  register_calib_capture(*calib);
}
}  // namespace imurt::cli
