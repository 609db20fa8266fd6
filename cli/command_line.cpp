#include "cli/command_line.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

namespace camdepth::cli {
namespace {

constexpr size_t kColumn = 32, kWidth = 100;

// Words filled into lines of at most width characters; paragraphs stay apart.
std::string wrap(const std::string& text, size_t width) {
  std::string out, line;
  std::istringstream paragraphs(text);
  for (std::string paragraph; std::getline(paragraphs, paragraph);) {
    if (!out.empty() || !line.empty()) out += line + "\n";
    line.clear();
    std::istringstream words(paragraph);
    for (std::string word; words >> word;) {
      if (!line.empty() && line.size() + 1 + word.size() > width) {
        out += line + "\n";
        line.clear();
      }
      line += (line.empty() ? "" : " ") + word;
    }
  }
  return out + line;
}

// CLI11's layout, with the help of options and the paragraphs after them filled to the width
// (CLI11 indents the lines of a description that has several).
class Formatter : public CLI::Formatter {
 public:
  std::string make_option_desc(const CLI::Option* o) const override {
    return wrap(o->get_description(), kWidth - kColumn);
  }
  std::string make_footer(const CLI::App* app) const override {
    const std::string footer = app->get_footer();
    return footer.empty() ? "" : wrap(footer, kWidth) + "\n";
  }
};

// Each CLI11 app next to the command it was made from.
using AppTable = std::vector<std::pair<CLI::App*, const Command*>>;

void add_options(CLI::App& app, const Command& c) {
  for (const Positional& p : c.positionals) {
    CLI::Option* o = app.add_option(p.name, p.help)->required();
    if (p.many) o->expected(1, CLI::detail::expected_max_vector_size)->allow_extra_args();
  }
  for (const Option& spec : c.options) {
    CLI::Option* o = nullptr;
    if (spec.value.empty()) {
      o = app.add_flag("--" + spec.name, spec.help);
    } else {
      o = app.add_option("--" + spec.name, spec.help)->type_name(spec.value);
      o->multi_option_policy(spec.repeatable ? CLI::MultiOptionPolicy::TakeAll
                                             : CLI::MultiOptionPolicy::TakeLast);
      if (!spec.choices.empty()) o->check(CLI::IsMember(spec.choices));
    }
    if (spec.required) o->required();
    if (spec.hidden) o->group("");
  }
}

void add_command(CLI::App& app, const Command& c, AppTable& table) {
  table.emplace_back(&app, &c);
  app.description(c.summary);
  app.footer(c.details);  // also when empty: a subcommand would inherit its parent's
  app.set_help_flag("-h,--help", "print this help and exit");
  auto formatter = std::make_shared<Formatter>();
  formatter->column_width(kColumn);
  app.formatter(formatter);
  add_options(app, c);
  for (const Command& sub : c.subcommands) add_command(*app.add_subcommand(sub.name), sub, table);
  if (!c.subcommands.empty()) app.require_subcommand(1);
}

// The command the parse chose: the deepest subcommand given.
CLI::App* chosen(CLI::App* app) {
  for (;;) {
    const std::vector<CLI::App*> subs = app->get_subcommands();
    if (subs.empty()) return app;
    app = subs.front();
  }
}

// "camdepth model init", for messages.
std::string path_of(CLI::App* app) {
  std::string path = app->get_name();
  for (CLI::App* p = app->get_parent(); p; p = p->get_parent()) path = p->get_name() + " " + path;
  return path;
}

Args args_of(CLI::App& app, const Command& c) {
  Args a;
  for (const Positional& p : c.positionals)
    for (const std::string& v : app.get_option(p.name)->results()) a.positional.push_back(v);
  for (const Option& spec : c.options) {
    const CLI::Option* o = app.get_option("--" + spec.name);
    if (o->count() == 0) continue;
    if (spec.value.empty()) {
      a.flags.push_back(spec.name);
      continue;
    }
    a.repeated[spec.name] = o->results();
    a.options[spec.name] = o->results().back();
  }
  return a;
}

// A word that names no command, or an unknown option, where a command is expected gets its own
// message, not CLI11's "a subcommand is required".
void check_command_words(const Command& root, int argc, char** argv) {
  const Command* node = &root;
  std::string path = root.name;
  for (int i = 1; i < argc && !node->subcommands.empty(); ++i) {
    const std::string word = argv[i];
    if (word.rfind('-', 0) == 0) {
      // A group takes only these; CLI11 would report the missing subcommand instead.
      const std::string name = word.substr(0, word.find('='));
      if (name == "-h" || name == "--help" || name == "--version" ||
          name.rfind("--generate-", 0) == 0)
        return;
      throw UsageError("unknown option " + name + " (" + path + " --help lists the options)");
    }
    const auto sub = std::find_if(node->subcommands.begin(), node->subcommands.end(),
                                  [&](const Command& s) { return s.name == word; });
    if (sub == node->subcommands.end())
      throw UsageError("unknown command '" + word + "' (" + path + " --help lists them)");
    node = &*sub;
    path += " " + word;
  }
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out.flush()) throw std::runtime_error(path + ": cannot write");
}

// Hidden options that write a file made from the program's declaration, then exit 0.
void add_generators(CLI::App& app, const Program& program) {
  const std::pair<const char*, std::string (*)(const Program&)> generators[] = {
      {"--generate-man-page", man_page}, {"--generate-bash-completion", bash_completion}};
  for (const auto& [flag, make] : generators)
    app.add_option_function<std::string>(
           flag,
           [&program, make = make](const std::string& path) {
             write_file(path, make(program));
             throw CLI::Success();
           },
           "write the generated file")
        ->group("");
}

int usage_failure(const std::string& where, const std::string& message) {
  std::cerr << where << ": " << message << "\nRun '" << where << " --help' for the usage.\n";
  return 2;
}

}  // namespace

std::string version() { return CAMDEPTH_VERSION; }

int run_program(const Program& program, int argc, char** argv) {
  CLI::App app;
  app.name(program.root.name);
  AppTable table;
  add_command(app, program.root, table);
  app.set_version_flag("--version", program.root.name + " " + version(), "print the version");
  add_generators(app, program);
  CLI::App* command = &app;
  try {
    check_command_words(program.root, argc, argv);
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
      return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
      return app.exit(e);
    } catch (const CLI::Success&) {
      return 0;  // a generator wrote its file
    } catch (const CLI::ParseError& e) {
      // CLI11 checks requirements before it reports unknown words, but the unknown flag is
      // the mistake to name: "--out is required" misleads whoever typed --ouput.
      CLI::App* at = chosen(&app);
      const std::vector<std::string> unknown = at->remaining();
      if (dynamic_cast<const CLI::RequiredError*>(&e) && !unknown.empty())
        return usage_failure(path_of(at), (unknown[0].rfind('-', 0) == 0 ? "unknown option "
                                                                         : "unexpected argument ") +
                                              unknown[0]);
      return usage_failure(path_of(at), e.what());
    }
    command = chosen(&app);
    const auto entry = std::find_if(table.begin(), table.end(),
                                    [&](const auto& row) { return row.first == command; });
    return entry->second->run(args_of(*command, *entry->second));
  } catch (const UsageError& e) {
    return usage_failure(path_of(command), e.what());
  }
}

bool Args::flag(const std::string& k) const {
  return std::find(flags.begin(), flags.end(), k) != flags.end();
}

std::string Args::get(const std::string& k, const std::string& fallback) const {
  const auto it = options.find(k);
  return it == options.end() ? fallback : it->second;
}

std::string Args::need(const std::string& k) const {
  if (!has(k)) throw UsageError("--" + k + " is required");
  return options.at(k);
}

std::vector<std::string> Args::all(const std::string& k) const {
  const auto it = repeated.find(k);
  return it == repeated.end() ? std::vector<std::string>{} : it->second;
}

double Args::number(const std::string& k) const {
  const std::string v = need(k);
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (end == v.c_str() || *end != '\0' || !std::isfinite(d))
    throw UsageError("--" + k + " is not a finite number: " + v);
  return d;
}

int Args::integer(const std::string& k, int lo, int hi) const {
  const double d = number(k);
  if (d != std::floor(d) || d < lo || d > hi)
    throw UsageError("--" + k + " must be an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  return static_cast<int>(d);
}

std::array<double, 4> Args::intrinsics() const {
  double fx = 0, fy = 0;
  if (has("f")) {
    if (has("fx") || has("fy")) throw UsageError("give --f or --fx/--fy, not both");
    fx = fy = number("f");
  } else {
    if (!has("fx") || !has("fy")) throw UsageError("--f (or --fx and --fy) is required");
    fx = number("fx");
    fy = number("fy");
  }
  return {fx, fy, number("cx"), number("cy")};
}

std::vector<Option> intrinsics_options() {
  return {{"f", "F", "focal length in pixels (fx = fy = F)"},
          {"fx", "FX", "horizontal focal length in pixels (with --fy)"},
          {"fy", "FY", "vertical focal length in pixels (with --fx)"},
          {"cx", "CX", "principal point x in pixels (the centre of pixel i is at i + 0.5)"},
          {"cy", "CY", "principal point y in pixels"}};
}

}  // namespace camdepth::cli
