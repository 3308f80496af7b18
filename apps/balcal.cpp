// The balcal command-line app: `balcal stats`, `balcal calibrate`, `balcal simulate`,
// `balcal design`, `balcal apply`.
// Exit codes: 0 success, 2 bad input or bad usage, 1 any other failure.

#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "balcal/version.hpp"
#include "commands.hpp"
#include "input_error.hpp"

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

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help, version or the usage error
    return code == 0 ? 0 : 2;
  } catch (const balcal::app::InputError& e) {
    std::cerr << "balcal: error: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "balcal: error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
