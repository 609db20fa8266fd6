// The command-line module: a program declared once is parsed by CLI11, answers --help and
// --version, refuses what it does not declare, and gives a man page and a bash completion that
// name what it parses.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "cli/command_line.h"

namespace camdepth::cli {
namespace {

// A small program of the shape of camdepth's: a command with a positional, options, a flag,
// a repeatable option and choices, and a group of subcommands.
struct Toy {
  Args seen;
  std::string ran;
  Program program() {
    std::vector<Option> options = intrinsics_options();
    options.push_back({"out", "DIR", "where it goes", true});
    options.push_back({"format", "FORMAT", "the format", false, false, {"exr", "png"}});
    options.push_back({"data", "SPEC", "a data set", false, true});
    options.push_back({"f16", "", "half floats"});
    auto keep = [this](const std::string& name) {
      return [this, name](const Args& a) {
        seen = a;
        ran = name;
        return 0;
      };
    };
    Command run{
        "run",   "run it",   "What run does.\n\nA second paragraph.", {{"IMAGE", "the image"}},
        options, keep("run")};
    Command make{"make", "make one", "", {}, {{"seed", "N", "the seed", true}}, keep("make")};
    Command group{"group", "a group", "", {}, {}, {}, {make}};
    Command send{
        "send",      "send many", "", {{"IMAGE", "the images", true}}, {{"out", "DIR", "where"}},
        keep("send")};
    return {{"toy", "a toy program", "", {}, {}, {}, {run, group, send}}, "0  ok\n2  usage", 1};
  }
};

// The exit code and what went to stdout and stderr.
struct Outcome {
  int code;
  std::string out, err;
};

// CLI11 and the module write to std::cout and std::cerr: both are captured around the run.
Outcome run(Toy& toy, std::vector<std::string> words) {
  words.insert(words.begin(), "toy");
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  std::stringstream out, err;
  std::streambuf* old_out = std::cout.rdbuf(out.rdbuf());
  std::streambuf* old_err = std::cerr.rdbuf(err.rdbuf());
  const Program program = toy.program();
  const int code = run_program(program, static_cast<int>(argv.size()), argv.data());
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  return {code, out.str(), err.str()};
}

TEST(CommandLine, ParsesWhatItDeclares) {
  Toy toy;
  const Outcome o = run(toy, {"run", "a.png", "--f", "500", "--cx=320", "--cy", "-7", "--out",
                              "dir", "--data", "x", "--data", "y", "--f16", "--format", "png"});
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(toy.ran, "run");
  EXPECT_EQ(toy.seen.positional, std::vector<std::string>{"a.png"});
  EXPECT_EQ(toy.seen.get("out"), "dir");
  EXPECT_EQ(toy.seen.get("cy"), "-7");  // a negative number is a value, not a flag
  EXPECT_EQ(toy.seen.all("data"), (std::vector<std::string>{"x", "y"}));
  EXPECT_TRUE(toy.seen.flag("f16"));
  EXPECT_FALSE(toy.seen.has("fx"));
  const auto k = toy.seen.intrinsics();
  EXPECT_EQ(k[0], 500);
  EXPECT_EQ(k[1], 500);
  EXPECT_EQ(k[2], 320);
}

TEST(CommandLine, ManyPositionalsMayComeBeforeAndAfterOptions) {
  Toy toy;
  ASSERT_EQ(run(toy, {"send", "a", "b", "--out", "d", "c"}).code, 0);
  EXPECT_EQ(toy.seen.positional, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(toy.seen.get("out"), "d");
  EXPECT_EQ(run(toy, {"send", "--out", "d"}).code, 2);
}

TEST(CommandLine, TheLastValueOfAnOptionWins) {
  Toy toy;
  ASSERT_EQ(run(toy, {"run", "a", "--out", "one", "--out", "two"}).code, 0);
  EXPECT_EQ(toy.seen.get("out"), "two");
}

TEST(CommandLine, SubcommandsOfAGroupRun) {
  Toy toy;
  ASSERT_EQ(run(toy, {"group", "make", "--seed", "3"}).code, 0);
  EXPECT_EQ(toy.ran, "make");
  EXPECT_EQ(toy.seen.integer("seed", 0, 9), 3);
}

TEST(CommandLine, HelpAndVersionExitZeroAndRunNothing) {
  Toy toy;
  const Outcome help = run(toy, {"run", "--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_EQ(toy.ran, "");
  EXPECT_NE(help.out.find("--format"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("A second paragraph."), std::string::npos) << help.out;
  EXPECT_EQ(run(toy, {"group", "make", "-h"}).code, 0);
  const Outcome shown = run(toy, {"--version"});
  EXPECT_EQ(shown.code, 0);
  EXPECT_EQ(shown.out, "toy " + version() + "\n");
  EXPECT_EQ(toy.ran, "");
}

TEST(CommandLine, RefusesWhatItDoesNotDeclareByName) {
  Toy toy;
  struct Case {
    std::vector<std::string> words;
    std::string named;
  };
  const std::vector<Case> cases = {
      {{"run", "a", "--out", "d", "--bogus", "1"}, "--bogus"},
      {{"run", "a", "--ouput", "d"}, "unknown option --ouput"},  // not "--out is required"
      {{"run", "a", "--out"}, "--out"},
      {{"run", "--out", "d"}, "IMAGE"},
      {{"run", "a", "b", "--out", "d"}, "b"},
      {{"run", "a", "--out", "d", "--format", "tiff"}, "tiff"},
      {{"frobnicate"}, "frobnicate"},
      {{"group", "break"}, "break"},
      {{"group"}, "subcommand"},
      {{"--bogus"}, "--bogus"},
      {{"group", "--bogus=3", "make"}, "--bogus"},
      {{}, "subcommand"},
  };
  for (const Case& c : cases) {
    const Outcome o = run(toy, c.words);
    EXPECT_EQ(o.code, 2) << c.named;
    EXPECT_NE(o.err.find(c.named), std::string::npos) << o.err;
    EXPECT_NE(o.err.find("--help"), std::string::npos) << o.err;
  }
  EXPECT_EQ(toy.ran, "");
}

TEST(CommandLine, ACommandsUsageErrorExitsTwoWithItsMessage) {
  Toy toy;
  const Outcome o = run(toy, {"run", "a", "--out", "d", "--f", "abc", "--cx", "1", "--cy", "1"});
  ASSERT_EQ(o.code, 0);  // the toy does not read its intrinsics; a command that does fails:
  EXPECT_THROW(toy.seen.intrinsics(), UsageError);
  ASSERT_EQ(run(toy, {"run", "a", "--out", "d", "--fx", "3"}).code, 0);
  EXPECT_THROW(toy.seen.intrinsics(), UsageError);
  EXPECT_THROW(toy.seen.need("cx"), UsageError);
  Program p = toy.program();
  p.root.subcommands[0].run = [](const Args&) -> int { throw UsageError("no such camera"); };
  std::string w0 = "toy", w1 = "run", w2 = "a", w3 = "--out", w4 = "d";
  char* argv[] = {w0.data(), w1.data(), w2.data(), w3.data(), w4.data()};
  std::stringstream err;
  std::streambuf* old = std::cerr.rdbuf(err.rdbuf());
  const int code = run_program(p, 5, argv);
  std::cerr.rdbuf(old);
  EXPECT_EQ(code, 2);
  EXPECT_EQ(err.str(), "toy run: no such camera\nRun 'toy run --help' for the usage.\n");
}

TEST(CommandLine, TheManPageNamesEveryCommandAndOption) {
  Toy toy;
  const std::string page = man_page(toy.program());
  EXPECT_EQ(page.find(".TH TOY 1 "), page.find(".TH"));
  for (const char* s :
       {".SS \"toy run\"", ".SS \"toy group make\"", "\\fB\\-\\-format\\fR \\fIFORMAT",
        "\\fB\\-\\-f16\\fR", "\\fB\\-\\-seed\\fR \\fIN\\fR", "\\fBexr\\fR", ".SH EXIT STATUS",
        ".B 2\nusage", "A second paragraph."})
    EXPECT_NE(page.find(s), std::string::npos) << s << "\n" << page;
  // No line of text may start with a dot or a quote: roff would take it for a request.
  std::istringstream lines(page);
  for (std::string line; std::getline(lines, line);)
    if (!line.empty() && line[0] == '\'') ADD_FAILURE() << line;
}

// The completion script, run by bash for a line typed so far.
std::string complete(const std::string& script, const std::vector<std::string>& words) {
  char path[] = "/tmp/camdepth-completion-XXXXXX";
  const int fd = mkstemp(path);
  EXPECT_GE(fd, 0);
  close(fd);
  std::string line;
  for (const std::string& w : words) line += " '" + w + "'";
  std::ofstream(path) << script << "COMP_WORDS=(" << line << ")\nCOMP_CWORD=" << words.size() - 1
                      << "\n_toy\nprintf '%s\\n' \"${COMPREPLY[@]}\"\n";
  std::FILE* p = popen(("bash " + std::string(path)).c_str(), "r");
  std::string out;
  for (int c; (c = std::fgetc(p)) != EOF;) out += static_cast<char>(c);
  pclose(p);
  std::remove(path);
  return out;
}

TEST(CommandLine, TheBashCompletionCompletesCommandsOptionsAndChoices) {
  if (std::system("bash -c true") != 0) GTEST_SKIP() << "no bash";
  Toy toy;
  const std::string script = bash_completion(toy.program());
  EXPECT_EQ(complete(script, {"toy", ""}), "run\ngroup\nsend\n");
  EXPECT_EQ(complete(script, {"toy", "gr"}), "group\n");
  EXPECT_EQ(complete(script, {"toy", "group", ""}), "make\n");
  EXPECT_EQ(complete(script, {"toy", "group", "make", "--s"}), "--seed\n");
  EXPECT_EQ(complete(script, {"toy", "run", "a.png", "--fo"}), "--format\n");
  EXPECT_EQ(complete(script, {"toy", "run", "--format", ""}), "exr\npng\n");
  EXPECT_EQ(complete(script, {"toy", "run", "--f", ""}), "\n");  // a number: nothing to offer
  EXPECT_EQ(complete(script, {"toy", "-"}), "--help\n--version\n");
}

}  // namespace
}  // namespace camdepth::cli
