// PLACEHOLDER: to be replaced by its owner in this session.
#include "commands.hpp"

namespace imurt::cli {
void register_record(CLI::App& app) { app.add_subcommand("record", "(not built yet)"); }
}  // namespace imurt::cli
