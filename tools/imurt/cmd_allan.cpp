// PLACEHOLDER: to be replaced by its owner in this session.
#include "commands.hpp"

namespace imurt::cli {
void register_allan(CLI::App& app) { app.add_subcommand("allan", "(not built yet)"); }
}  // namespace imurt::cli
