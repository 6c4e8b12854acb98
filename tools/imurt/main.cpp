// imurt: command-line front end. Thin: every subcommand calls library code.
// Exit status (docs/errors.md): 0 success; 1 the command failed on its input (a file, a device, a value it
// checked); 2 usage: the command line itself could not be parsed (unknown command or option, a missing argument, a
// value of the wrong type). Every error is one line `imurt <command>: error: <what>` on stderr.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "commands.hpp"
#include "flag_checks.hpp"

namespace {

// "imurt calib multi-pose": the deepest subcommand the parser reached.
std::string command_path(const CLI::App& app, const CLI::App*& deepest) {
  std::string path = app.get_name().empty() ? "imurt" : app.get_name();
  deepest = &app;
  for (;;) {
    const std::vector<CLI::App*> subs = deepest->get_subcommands();
    if (subs.empty()) return path;
    deepest = subs.front();
    path += " " + deepest->get_name();
  }
}

std::string names_of(const CLI::App& app) {
  std::string out;
  for (const CLI::App* s : app.get_subcommands([](const CLI::App*) { return true; })) {
    if (!out.empty()) out += ", ";
    out += s->get_name();
  }
  return out;
}

// An unknown command word (`imurt sim` misspelled, `imurt calib six-fcae`): named before CLI11 sees it, which would
// only say that a subcommand is required. Returns the exit status, or -1 when the words are fine.
int check_command_words(const CLI::App& root, int argc, char** argv) {
  const CLI::App* at = &root;
  std::string path = "imurt";
  for (int i = 1; i < argc; ++i) {
    const std::string w = argv[i];
    if (w.empty() || w[0] == '-') return -1;  // an option: CLI11 takes it from here
    const auto subs = at->get_subcommands([](const CLI::App*) { return true; });
    if (subs.empty()) return -1;  // a command with positional arguments
    const CLI::App* next = nullptr;
    for (const CLI::App* s : subs)
      if (s->check_name(w)) next = s;
    if (next == nullptr) {
      std::fprintf(stderr, "%s: error: unknown command '%s' (expected one of: %s; %s --help)\n", path.c_str(),
                   w.c_str(), names_of(*at).c_str(), path.c_str());
      return 2;
    }
    at = next;
    path += " " + w;
  }
  return -1;
}

std::string expected_type(const std::string& type_name) {
  if (type_name.rfind("UINT", 0) == 0) return "a non-negative integer";
  if (type_name.rfind("INT", 0) == 0) return "an integer";
  if (type_name.rfind("FLOAT", 0) == 0) return "a number";
  if (type_name.rfind("TEXT", 0) == 0) return "text";
  return type_name.empty() ? std::string("a valid value") : type_name;
}

// CLI11's message, made to name the flag and what it expects.
std::string usage_message(const CLI::ParseError& e, const CLI::App& cmd) {
  if (dynamic_cast<const CLI::ValidationError*>(&e) != nullptr) return imurt::cli::validation_text(e);  // a range
  std::string what = e.what();
  const std::vector<std::string> extra = cmd.remaining();
  if (!extra.empty() && (dynamic_cast<const CLI::RequiredError*>(&e) != nullptr ||
                         dynamic_cast<const CLI::ExtrasError*>(&e) != nullptr)) {
    std::string list;
    for (const std::string& x : extra) list += (list.empty() ? "" : " ") + x;
    return (extra.front().rfind('-', 0) == 0 ? "unknown option " : "unexpected argument ") + list;
  }
  static const std::string kConvert = "Could not convert: ";
  if (what.rfind(kConvert, 0) == 0) {
    const std::string rest = what.substr(kConvert.size());  // "--rate = nan"
    const std::size_t eq = rest.find(" = ");
    if (eq != std::string::npos) {
      const std::string flag = rest.substr(0, eq), value = rest.substr(eq + 3);
      const CLI::Option* o = cmd.get_option_no_throw(flag);
      return flag + " '" + value + "': expected " + expected_type(o != nullptr ? o->get_type_name() : "");
    }
  }
  return what;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"imurt: real-time IMU driver and calibration toolkit for IG1-class IMUs (LPBUS over serial)", "imurt"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "imurt 0.1.0");
  app.footer("Exit status: 0 success, 1 the command failed on its input, 2 usage (docs/errors.md).");
  imurt::cli::register_sim(app);
  imurt::cli::register_stream(app);
  imurt::cli::register_record(app);
  imurt::cli::register_replay(app);
  imurt::cli::register_ports(app);
  imurt::cli::register_calib(app);
  imurt::cli::register_allan(app);
  imurt::cli::register_echo(app);
  imurt::cli::register_monitor(app);
  if (const int status = check_command_words(app, argc, argv); status >= 0) return status;
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::RuntimeError& e) {  // a command failed; it printed its error
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    const CLI::App* cmd = nullptr;
    const std::string path = command_path(app, cmd);
    std::fprintf(stderr, "%s: error: %s (%s --help)\n", path.c_str(), usage_message(e, *cmd).c_str(), path.c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "imurt: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
