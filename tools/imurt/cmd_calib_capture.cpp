// PLACEHOLDER: to be replaced by its owner in this session.
#include "commands.hpp"

namespace imurt::cli {
void register_calib_capture(CLI::App& calib) { calib.add_subcommand("capture", "(not built yet)"); }
}  // namespace imurt::cli
