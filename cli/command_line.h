#pragma once
// The command lines of camdepth's four programs (camdepth, camdepth-client, camdepthd,
// camdepth-train). Each program declares its commands and their options once, as a Program;
// CLI11 parses from that declaration, and --help, --version, the man page and the bash
// completion are all made from it, so usage text and parsing cannot drift apart.
//
// Exit codes shared by every program: 0 ok (also --help and --version), 2 usage or invalid
// input. The other codes are each program's own (its Program::exit_status says them).
#include <array>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "engine/error.h"

namespace camdepth::cli {

// A bad command line or invalid input found by a command: exit code 2, with a pointer to the
// command's --help.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The exit code of an engine error, the same for every command: 2 invalid input, 3 invalid
// model file, 1 anything else (device, I/O).
inline int exit_code(ErrorKind kind) {
  return kind == ErrorKind::kInvalidArgument ? 2 : kind == ErrorKind::kInvalidModel ? 3 : 1;
}

// --name VALUE, or the flag --name when value is empty.
struct Option {
  Option(std::string name, std::string value, std::string help, bool required = false,
         bool repeatable = false, std::vector<std::string> choices = {})
      : name(std::move(name)),
        value(std::move(value)),
        help(std::move(help)),
        required(required),
        repeatable(repeatable),
        choices(std::move(choices)) {}
  std::string name;   // without the dashes
  std::string value;  // what it takes, as usage shows it (F, DIR, WxH); "" for a flag
  std::string help;
  bool required = false;
  bool repeatable = false;           // every value is kept (Args::all); else the last one wins
  std::vector<std::string> choices;  // the only values accepted; empty for any
  bool hidden = false;               // parsed, but in no help, man page or completion
};

struct Positional {
  Positional(std::string name, std::string help, bool many = false)
      : name(std::move(name)), help(std::move(help)), many(many) {}
  std::string name;  // as usage shows it: IMAGE
  std::string help;
  bool many = false;  // one or more, else exactly one
};

struct Args;

// A command: either it runs (run is set) or it groups subcommands (camdepth model init).
struct Command {
  Command(std::string name, std::string summary, std::string details,
          std::vector<Positional> positionals, std::vector<Option> options,
          std::function<int(const Args&)> run, std::vector<Command> subcommands = {})
      : name(std::move(name)),
        summary(std::move(summary)),
        details(std::move(details)),
        positionals(std::move(positionals)),
        options(std::move(options)),
        run(std::move(run)),
        subcommands(std::move(subcommands)) {}
  std::string name;
  std::string summary;  // one line
  std::string details;  // paragraphs after the options in --help, and in the man page
  std::vector<Positional> positionals;
  std::vector<Option> options;
  std::function<int(const Args&)> run;
  std::vector<Command> subcommands;
};

struct Program {
  Command root;             // root.name is the program's name
  std::string exit_status;  // one line per code: "2  usage or invalid input"
  int man_section;          // 1 for commands, 8 for the daemon
};

// What the command line gave the command that runs.
struct Args {
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;                // the last value of each option
  std::map<std::string, std::vector<std::string>> repeated;  // every value, in order
  std::vector<std::string> flags;

  bool has(const std::string& k) const { return options.count(k) > 0; }
  bool flag(const std::string& k) const;
  std::string get(const std::string& k, const std::string& fallback = "") const;
  std::string need(const std::string& k) const;
  std::vector<std::string> all(const std::string& k) const;
  double number(const std::string& k) const;  // finite
  int integer(const std::string& k, int lo, int hi) const;
  // --f F (fx = fy) or --fx FX --fy FY, then --cx CX --cy CY: {fx, fy, cx, cy} in pixels.
  std::array<double, 4> intrinsics() const;
};

// The options of intrinsics_options(), shared by every command that takes a camera.
std::vector<Option> intrinsics_options();

// Parses argv against the program and runs the chosen command. --help and --version print
// and return 0; a bad command line or a UsageError prints the message and returns 2. Other
// exceptions of the command pass through to the caller, which knows its exit codes.
// Two hidden options write what the build installs: --generate-man-page FILE and
// --generate-bash-completion FILE.
int run_program(const Program& program, int argc, char** argv);

// The program's version, the project's (CMakeLists.txt).
std::string version();

// roff for man(1), section 1.
std::string man_page(const Program& program);
// A bash completion script for the program: commands, options, choices and file names.
std::string bash_completion(const Program& program);

}  // namespace camdepth::cli
