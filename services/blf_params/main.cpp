// blf_params: the tables of docs/scenario_schema.md from the declared parameters
// (common/scenario/params.hpp), so that a parameter is declared once.
//   blf_params SECTION         print the table of one declared section
//   blf_params --check FILE    exit 1, naming them, if a generated block of FILE is stale
//   blf_params --write FILE    regenerate every block of FILE
// A block sits between "<!-- params: SECTION -->" and "<!-- end params: SECTION -->".
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "scenario/params.hpp"

namespace {

// FILE with every block regenerated; `stale` gets the sections that differed, `missing` those
// declared but without a block.
std::string regenerate(const std::string& text, std::vector<std::string>& stale,
                       std::vector<std::string>& missing) {
  std::string out = text;
  for (std::string_view section : blf::declared_sections()) {
    const std::string open = "<!-- params: " + std::string(section) + " -->\n";
    const std::string close = "<!-- end params: " + std::string(section) + " -->";
    const std::size_t a = out.find(open);
    const std::size_t b = a == std::string::npos ? a : out.find(close, a);
    if (b == std::string::npos) {
      missing.emplace_back(section);
      continue;
    }
    const std::size_t body = a + open.size();
    const std::string table = blf::params_markdown(section);
    if (out.compare(body, b - body, table) != 0) stale.emplace_back(section);
    out.replace(body, b - body, table);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Tables of docs/scenario_schema.md from the declared parameters"};
  std::string section, check, write;
  app.add_option("section", section, "Print this section's table");
  app.add_option("--check", check, "Fail if a generated block of this file is stale");
  app.add_option("--write", write, "Regenerate every block of this file");
  CLI11_PARSE(app, argc, argv);
  try {
    if (!section.empty()) {
      std::fputs(blf::params_markdown(section).c_str(), stdout);
      return 0;
    }
    const std::string file = check.empty() ? write : check;
    if (file.empty()) {
      for (auto s : blf::declared_sections()) std::printf("%.*s\n", int(s.size()), s.data());
      return 0;
    }
    std::ifstream in(file);
    if (!in) throw std::runtime_error("cannot read " + file);
    std::stringstream ss;
    ss << in.rdbuf();
    std::vector<std::string> stale, missing;
    const std::string out = regenerate(ss.str(), stale, missing);
    for (const auto& m : missing)
      std::fprintf(stderr, "%s: no block for %s\n", file.c_str(), m.c_str());
    if (!write.empty()) {
      std::ofstream(file) << out;
      return missing.empty() ? 0 : 1;
    }
    for (const auto& s : stale) {
      std::fprintf(stderr,
                   "%s: the table of %s differs from its declaration; run blf_params "
                   "--write %s\n",
                   file.c_str(), s.c_str(), file.c_str());
    }
    return stale.empty() && missing.empty() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "blf_params: %s\n", e.what());
    return 2;
  }
}
