// PLACEHOLDER: to be replaced by its owner in this session.
#include "commands.hpp"

namespace imurt::cli {
void register_calib(CLI::App& app) { app.add_subcommand("calib", "(not built yet)"); }
}  // namespace imurt::cli
