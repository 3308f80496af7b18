#pragma once
/// \file commands.hpp
/// Each sub-command registers itself on the CLI11 app and runs through a callback. A command
/// reports bad input by throwing balcal::app::InputError (main prints it, exit code 2).

#include <CLI/CLI.hpp>

namespace balcal::cli {

/// `balcal stats`: error tables per method and inclination set (cmd_stats.cpp).
void add_stats_command(CLI::App& app);
/// `balcal calibrate`: correction matrices for firmware (cmd_calibrate.cpp).
void add_calibrate_command(CLI::App& app);
/// `balcal simulate`: synthetic turntable data from an error model (cmd_simulate.cpp).
void add_simulate_command(CLI::App& app);
/// `balcal design`: predicted errors of designs, analytic and Monte Carlo (cmd_design.cpp).
void add_design_command(CLI::App& app);
/// `balcal apply`: a survey log replayed through a correction (cmd_apply.cpp).
void add_apply_command(CLI::App& app);

}  // namespace balcal::cli
