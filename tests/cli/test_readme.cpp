// The README is a user's guide whose commands run as written: every `motionlab ...` line of its fenced
// blocks names a real (sub)command, each --flag it uses is an option of that command, the read-only ones
// (list, config show) succeed as written from the repository root, and the whole file stays short.
#include <gtest/gtest.h>

#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "core/fs.hpp"
#include "core/strings.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::test;

namespace {

// Every line of the fenced blocks that runs motionlab, continuation lines joined and comments dropped.
std::vector<std::string> readme_commands(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line, pending;
  bool fenced = false;
  while (std::getline(in, line)) {
    line.erase(0, line.find_first_not_of(' ') == std::string::npos ? line.size() : line.find_first_not_of(' '));
    if (line.rfind("```", 0) == 0) {
      fenced = !fenced;
      continue;
    }
    if (!fenced) continue;
    if (!line.empty() && line.back() == '\\') {
      pending += line.substr(0, line.size() - 1) + " ";
      continue;
    }
    line = pending + line;
    pending.clear();
    if (const auto hash = line.find(" #"); hash != std::string::npos) line = line.substr(0, hash);
    std::istringstream words(line);
    std::string first;
    words >> first;
    if (first == "build/release/motionlab" || first == "motionlab") out.push_back(line);
  }
  return out;
}

// The commands of the command-line table: each `...` of a row's first cell that starts with a command word.
std::vector<std::string> table_commands(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  static const std::regex code("`([^`]+)`"), command("^[a-z]+( .*)?$");
  while (std::getline(in, line)) {
    if (line.rfind("| `", 0) != 0) continue;
    const std::string cell = line.substr(1, line.find('|', 1) - 1);
    for (std::sregex_iterator it(cell.begin(), cell.end(), code), end; it != end; ++it)
      if (std::regex_match((*it)[1].str(), command)) out.push_back("motionlab " + (*it)[1].str());
  }
  return out;
}

// Words of a command line; the brackets of optional parts are dropped ("[--export" -> "--export").
std::vector<std::string> tokens(const std::string& line) {
  std::vector<std::string> t;
  std::istringstream in(line);
  std::string w;
  while (in >> w) {
    while (!w.empty() && (w.front() == '[' || w.front() == '(')) w.erase(w.begin());
    while (!w.empty() && (w.back() == ']' || w.back() == ')' || w.back() == ',')) w.pop_back();
    if (!w.empty()) t.push_back(w);
  }
  return t;
}

struct Parsed {
  std::vector<std::string> global, path, rest;
};

Parsed parse(const std::string& line) {
  Parsed p;
  auto t = tokens(line);
  std::size_t i = 1;
  for (; i < t.size() && t[i].rfind("-", 0) == 0; ++i) {  // global options before the command
    p.global.push_back(t[i]);
    if ((t[i] == "--threads" || t[i] == "--log-level") && i + 1 < t.size()) p.global.push_back(t[++i]);
  }
  static const std::regex word("^[a-z]+$");
  for (; i < t.size() && std::regex_match(t[i], word); ++i) p.path.push_back(t[i]);
  for (; i < t.size(); ++i) p.rest.push_back(t[i]);
  return p;
}

// The help of the deepest real subcommand on `path` (its usage line names the path), and its depth.
std::pair<std::string, std::size_t> help_of(const std::vector<std::string>& path) {
  static std::map<std::vector<std::string>, std::pair<std::string, std::size_t>> memo;
  if (const auto it = memo.find(path); it != memo.end()) return it->second;
  auto& slot = memo[path];
  for (std::size_t k = path.size(); k >= 1; --k) {
    std::vector<std::string> args(path.begin(), path.begin() + long(k));
    args.push_back("--help");
    const auto r = run_motionlab(args);
    if (r.exit_code != 0) continue;
    std::string joined = "motionlab";
    for (std::size_t j = 0; j < k; ++j) joined += " " + path[j];
    if (r.out.find(joined + " ") != std::string::npos || r.out.find(joined + "\n") != std::string::npos)
      return slot = {r.out, k};
  }
  return slot;
}

}  // namespace

TEST(Readme, IsShortEnoughForAUsersGuide) {
  const std::string text = read_file(source_dir() / "README.md");
  EXPECT_LT(text.size(), 12000u) << "README.md: " << text.size() << " characters; move detail to docs/";
  for (const char* doc : {"docs/findings.md", "docs/reference.md", "docs/run-folder.md"})
    EXPECT_NE(text.find(doc), std::string::npos) << "README.md does not point to " << doc;
  EXPECT_EQ(text.find("../shared"), std::string::npos) << "README.md points outside the repository";
}

TEST(Readme, EveryCommandItShowsNamesRealCommandsAndOptions) {
  const std::string text = read_file(source_dir() / "README.md");
  auto commands = readme_commands(text);
  ASSERT_GE(commands.size(), 10u) << "the README shows fewer motionlab commands than expected";
  const auto table = table_commands(text);
  ASSERT_GE(table.size(), 15u) << "the command-line table lists fewer commands than expected";
  commands.insert(commands.end(), table.begin(), table.end());
  std::set<std::string> seen;
  const std::string global_help = run_motionlab({"--help"}).out;
  for (const auto& line : commands) {
    SCOPED_TRACE(line);
    const Parsed p = parse(line);
    ASSERT_FALSE(p.path.empty()) << "no command word";
    const auto [help, depth] = help_of(p.path);
    ASSERT_GT(depth, 0u) << "`motionlab " << p.path[0] << " --help` fails or does not describe it";
    seen.insert(p.path[0]);
    std::vector<std::string> flags = p.global;
    for (const auto& t : p.rest)
      if (t.rfind("--", 0) == 0) flags.push_back(t.substr(0, t.find('=')));
    for (const auto& f : flags) {
      if (f.rfind("--", 0) != 0) continue;  // a value of a global option
      EXPECT_TRUE(help.find(f) != std::string::npos || global_help.find(f) != std::string::npos)
          << f << " is not an option of `motionlab " << p.path[0] << (depth > 1 ? " " + p.path[1] : "") << "`";
    }
  }
  for (const char* c : {"list", "config", "data", "train", "eval", "loss", "model", "sweep", "report", "demo"})
    EXPECT_TRUE(seen.count(c)) << "the README never shows `motionlab " << c << "`";
}

TEST(Readme, ReadOnlyCommandsRunAsWritten) {
  int ran = 0;
  for (const auto& line : readme_commands(read_file(source_dir() / "README.md"))) {
    const Parsed p = parse(line);
    const bool read_only = (!p.path.empty() && p.path[0] == "list") ||
                           (p.path.size() >= 2 && p.path[0] == "config" && (p.path[1] == "show" || p.path[1] == "keys"));
    if (!read_only) continue;
    SCOPED_TRACE(line);
    auto args = tokens(line);
    args.erase(args.begin());
    const auto r = run_motionlab(args, source_dir());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_FALSE(r.out.empty());
    ++ran;
  }
  EXPECT_GE(ran, 2);
}

// docs/reference.md's name lists are `motionlab list` itself (the block scripts/gen-reference.sh writes), so
// a new penalty, preset, network, method, world profile or ground segmenter cannot leave them behind.
TEST(Docs, ReferenceNamesAreTheRegistries) {
  const std::string text = read_file(source_dir() / "docs/reference.md");
  const std::string begin = "<!-- generated by scripts/gen-reference.sh from `motionlab list`: do not edit -->\n```text\n";
  const auto a = text.find(begin);
  ASSERT_NE(a, std::string::npos) << "docs/reference.md: no generated block of names";
  const auto b = text.find("```\n<!-- end of generated names -->", a);
  ASSERT_NE(b, std::string::npos) << "docs/reference.md: the generated block of names is not closed";
  const auto r = run_motionlab({"list"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(text.substr(a + begin.size(), b - a - begin.size()), r.out)
      << "docs/reference.md: the names differ from `motionlab list`: run bash scripts/gen-reference.sh";
}
