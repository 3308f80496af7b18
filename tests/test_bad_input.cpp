// The bad-input corpus (tests/data/bad/cases.tsv): every file through `balcal stats`, with its
// exit code and message; on failure nothing may reach stdout.

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "cli_support.hpp"

namespace {

struct Case {
  std::string file;
  int exit_code;
  std::string stream;
  std::string message;
};

std::vector<Case> read_cases(const std::string& dir) {
  std::ifstream in(dir + "/cases.tsv");
  std::vector<Case> cases;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream s(line);
    Case c;
    std::string code;
    std::getline(s, c.file, '\t');
    std::getline(s, code, '\t');
    std::getline(s, c.stream, '\t');
    std::getline(s, c.message);
    c.exit_code = std::stoi(code);
    cases.push_back(c);
  }
  return cases;
}

}  // namespace

TEST_CASE("every file of the bad-input corpus gives its exit code and message") {
  const std::string dir = std::string(BALCAL_SOURCE_DIR) + "/tests/data/bad";
  const std::vector<Case> cases = read_cases(dir);
  REQUIRE(cases.size() >= 15);
  for (const Case& c : cases) {
    INFO("case " << c.file);
    const auto r = balcal::test::run_balcal("stats '" + dir + "/" + c.file + "'");
    CHECK(r.exit_code == c.exit_code);
    if (c.stream == "stderr") {
      CHECK(r.out.empty());
      CHECK(r.err.find(c.message) != std::string::npos);
      CHECK(r.err.rfind("balcal: error: ", 0) == 0);
    } else {
      CHECK(r.err.empty());
      CHECK(r.out.find(c.message) != std::string::npos);
    }
  }
}
