// PLACEHOLDER: to be replaced by its owner in this session.
#include "commands.hpp"

namespace imurt::cli {
void register_stream(CLI::App& app) { app.add_subcommand("stream", "(not built yet)"); }
}  // namespace imurt::cli
