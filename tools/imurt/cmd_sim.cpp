// PLACEHOLDER: to be replaced by its owner in this session.
#include "commands.hpp"

namespace imurt::cli {
void register_sim(CLI::App& app) { app.add_subcommand("sim", "(not built yet)"); }
}  // namespace imurt::cli
