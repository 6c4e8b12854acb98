// PLACEHOLDER: to be replaced by its owner in this session.
#include "commands.hpp"

namespace imurt::cli {
void register_replay(CLI::App& app) { app.add_subcommand("replay", "(not built yet)"); }
}  // namespace imurt::cli
