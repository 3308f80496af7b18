// The balcal command-line app: `balcal stats`, `balcal calibrate`, `balcal simulate`,
// `balcal design`, `balcal apply`.
// Exit codes, every command (docs/reliability.md): 0 success, 1 an I/O or system failure (a
// failed write included), 2 bad input or bad usage.

#include <algorithm>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "balcal/version.hpp"
#include "commands.hpp"
#include "io/csv_fields.hpp"
#include "io/input_error.hpp"
#include "io/output_file.hpp"

namespace {

/// Levenshtein distance of two short ASCII words.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::vector<const CLI::App*> commands(const CLI::App& app) {
  return app.get_subcommands([](const CLI::App*) { return true; });
}

bool is_command(const CLI::App& app, const std::string& name) {
  const auto all = commands(app);
  return std::any_of(all.begin(), all.end(),
                     [&name](const CLI::App* sub) { return sub->check_name(name); });
}

/// The message for a first argument that is no command, with the nearest command's name.
std::string unknown_command_message(const std::string& given, const CLI::App& app) {
  std::string names;
  std::string nearest;
  std::size_t best = 3;  // suggest only within two edits, or a prefix
  for (const CLI::App* sub : commands(app)) {
    const std::string& name = sub->get_name();
    names += (names.empty() ? "" : ", ") + name;
    const std::size_t d = name.starts_with(given) ? 1 : edit_distance(given, name);
    if (d < best) {
      best = d;
      nearest = name;
    }
  }
  std::string message = "unknown command " + balcal::app::csv::quote(given);
  if (!nearest.empty()) message += "; did you mean '" + nearest + "'?";
  return message + " (commands: " + names + "; balcal --help)";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "balcal: accelerometer attitude correction for drilling tools near vertical.\n"
      "Computes correction matrices from turntable calibration positions (TC, BC, ABC, EABC,\n"
      "EABC-blend, EABC-mean, LS) and the paper's error tables; simulates turntable data; replays "
      "survey\n"
      "logs through a correction (`balcal apply`).\n"
      "Run `balcal stats` for the error tables of the bundled sample.",
      "balcal"};
  app.set_version_flag("--version", std::string("balcal ") + balcal::version_string);
  app.require_subcommand(1);
  balcal::cli::add_stats_command(app);
  balcal::cli::add_calibrate_command(app);
  balcal::cli::add_simulate_command(app);
  balcal::cli::add_design_command(app);
  balcal::cli::add_apply_command(app);

  if (argc >= 2 && argv[1][0] != '-' && !is_command(app, argv[1])) {
    std::cerr << "balcal: error: " << unknown_command_message(argv[1], app) << '\n';
    return 2;
  }
  int code = 0;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    code = app.exit(e) == 0 ? 0 : 2;  // prints help, version or the usage error
  } catch (const balcal::app::InputError& e) {
    std::cerr << "balcal: error: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "balcal: error: " << e.what() << '\n';
    return 1;
  }
  // Whatever the command wrote to stdout must have arrived: a full disk is exit 1, not 0.
  try {
    balcal::app::finish_stdout();
  } catch (const std::exception& e) {
    std::cerr << "balcal: error: " << e.what() << '\n';
    return 1;
  }
  return code;
}
