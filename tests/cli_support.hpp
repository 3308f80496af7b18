#pragma once
// Runs the balcal executable from tests and captures exit code, stdout and stderr.

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

namespace balcal::test {

/// Whether this test program is built with AddressSanitizer (whose shadow memory counts in RSS).
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif
#else
constexpr bool kAddressSanitizer = false;
#endif

/// `p` in single quotes, for a shell command.
inline std::string quoted(const std::filesystem::path& p) {
  std::string q = "'";  // appends only: GCC 12's -Wrestrict misfires on "x" + std::string at -O3
  q.append(p.string()).append("'");
  return q;
}

/// Whether `text` holds `part`.
inline bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

/// A fresh, empty temporary directory for one test.
inline std::filesystem::path temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("balcal_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Runs `BALCAL_CLI args` through the shell (arguments are passed as written), standard input
/// from the file `stdin_path`.
inline CommandResult run_balcal(const std::string& args,
                                const std::string& stdin_path = "/dev/null") {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string tag = std::to_string(::getpid());  // ctest runs test programs in parallel
  const auto out = dir / ("balcal_cli_stdout_" + tag + ".txt");
  const auto err = dir / ("balcal_cli_stderr_" + tag + ".txt");
  const std::string cmd = std::string("'") + BALCAL_CLI + "' " + args + " >'" + out.string() +
                          "' 2>'" + err.string() + "' <'" + stdin_path + "'";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(out);
  r.err = read_file(err);
  return r;
}

inline std::string sample_path() {
  return std::string(BALCAL_SOURCE_DIR) + "/data/sample_turntable.csv";
}

}  // namespace balcal::test
