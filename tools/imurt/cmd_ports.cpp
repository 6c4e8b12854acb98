// PLACEHOLDER: to be replaced by its owner in this session.
#include "commands.hpp"

namespace imurt::cli {
void register_ports(CLI::App& app) { app.add_subcommand("ports", "(not built yet)"); }
}  // namespace imurt::cli
