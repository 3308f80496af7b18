#pragma once
/// \file firmware_export.hpp
/// `balcal calibrate … --format cpp|c [--scalar float|double]` (docs/calibration-file.md,
/// "Firmware export"): the whole correction table of a calibration as one self-contained header
/// with the applier — interpolation in inclination, the rule (mean, sector selection, least
/// squares), the iteration of balcal::solve(CorrectionTable, M) and the attitude solve — in plain
/// C++17 (no Eigen, no heap, no exceptions, no RTTI; <cmath> only) or C99 (<math.h> only). It
/// computes what `balcal apply --cal tool.json` computes, in the same order of operations. A
/// calibration with a temperature grid gives the grid and solve(m, temperature_c), the
/// iteration of balcal::solve(TemperatureTable, M, t).

#include <iosfwd>
#include <string_view>

#include "calibration/calibration_file.hpp"

namespace balcal::app {

enum class FirmwareLanguage { cpp, c };
enum class FirmwareScalar { f64, f32 };

/// Writes the header. `name`: the C++ namespace, or the C prefix of every identifier (an
/// identifier; InputError otherwise). Throws InputError when the file's rule has no firmware
/// applier here.
void write_firmware_header(std::ostream& out, const CalibrationFile& file,
                           FirmwareLanguage language, FirmwareScalar scalar,
                           std::string_view name = "balcal_cal");

}  // namespace balcal::app
