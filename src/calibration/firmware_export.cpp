/// \file firmware_export.cpp
/// The firmware header (firmware_export.hpp): data tables and one applier text for C99 and C++17,
/// its operations in the order balcal's CorrectionTable, Correction and solve_attitude_deg do
/// them, so that double agrees with `balcal apply` to rounding.

#include "calibration/firmware_export.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <numbers>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "io/input_error.hpp"
#include "report/report.hpp"

namespace balcal::app {

namespace {

/// The applier, in pieces, with @TOKENS@ replaced: @T@ scalar type, @P@ identifier prefix, @L@
/// linkage, @ATAN2@ @HYPOT@ @FABS@ @ISFINITE@ the math functions, @G@ matrices per set, @HALF@ ½.
/// The attitude of a vector and the matrix product.
constexpr std::string_view kApplierVector = R"(
/* Attitude of a corrected vector G (balcal::solve_attitude_deg). */
@L@ void @P@solve_vector(const @T@ g[3], @T@* inclination_deg, @T@* toolface_deg, int* status) {
  @T@ h, n, t;
  if (!(@ISFINITE@(g[0]) && @ISFINITE@(g[1]) && @ISFINITE@(g[2]))) {
    *inclination_deg = (@T@)NAN;
    *toolface_deg = (@T@)NAN;
    *status = @P@STATUS_NON_FINITE_INPUT;
    return;
  }
  h = @HYPOT@(g[0], g[1]);
  n = @HYPOT@(h, g[2]);
  if (n == 0) {
    *inclination_deg = 0;
    *toolface_deg = 0;
    *status = @P@STATUS_ZERO_VECTOR;
    return;
  }
  *inclination_deg = @ATAN2@(h, g[2]) * @P@DEG_PER_RAD;
  if (h <= @P@TOOLFACE_THRESHOLD * n) {
    *toolface_deg = 0;
    *status = @P@STATUS_TOOLFACE_UNDEFINED;
    return;
  }
  t = @ATAN2@(g[1], g[0]) * @P@DEG_PER_RAD;
  if (t < 0) t += 360;
  if (t >= 360) t = 0;
  *toolface_deg = t;
  *status = @P@STATUS_OK;
}

@L@ void @P@multiply(@T@ (*c)[3], const @T@ m[3], @T@ out[3]) {
  int r;
  for (r = 0; r < 3; ++r) out[r] = c[r][0] * m[0] + c[r][1] * m[1] + c[r][2] * m[2];
}

)";

/// The mean of the group matrices c (least squares: c[0]) into `mean`, the end of both
/// correction_at's.
constexpr std::string_view kApplierMean = R"(  for (r = 0; r < 3; ++r) {
    for (k = 0; k < 3; ++k) {
      @T@ sum = 0;
      for (g = 0; g < @G@; ++g) sum += c[g][r][k];
      mean[r][k] = @P@RULE == @P@RULE_LEAST_SQUARES ? c[0][r][k] : sum / (@T@)@G@;
    }
  }
  return range;
})";

/// The matrices of a table over inclination at an inclination.
constexpr std::string_view kApplierInclination =
    R"(/* The matrices at an inclination (balcal::CorrectionTable::at): each group matrix interpolated
   linearly between the neighbouring sets, the end set's outside the table; and their mean. */
@L@ int @P@correction_at(@T@ inclination_deg, @T@ c[@G@][3][3], @T@ mean[3][3]) {
  int j = 0, range = @P@RANGE_INSIDE, g, r, k;
  @T@ w = 0;
  if (!(inclination_deg >= @P@inclinations_deg[0])) {
    range = (@P@SET_COUNT == 1 && inclination_deg == @P@inclinations_deg[0])
                ? @P@RANGE_INSIDE : @P@RANGE_CLAMPED_BELOW;
  } else if (inclination_deg >= @P@inclinations_deg[@P@SET_COUNT - 1]) {
    j = @P@SET_COUNT - 1;
    range = inclination_deg == @P@inclinations_deg[j] ? @P@RANGE_INSIDE
                                                      : @P@RANGE_CLAMPED_ABOVE;
  } else {
    while (@P@inclinations_deg[j + 1] <= inclination_deg) ++j;
    w = (inclination_deg - @P@inclinations_deg[j]) /
        (@P@inclinations_deg[j + 1] - @P@inclinations_deg[j]);
  }
  for (g = 0; g < @G@; ++g) {
    for (r = 0; r < 3; ++r) {
      for (k = 0; k < 3; ++k) {
        if (w == 0) {
          c[g][r][k] = @P@matrices[j][g][r][k];
        } else {
          c[g][r][k] = @P@matrices[j][g][r][k] * (1 - w) + @P@matrices[j + 1][g][r][k] * w;
        }
      }
    }
  }
@MEAN@
)";

/// Sector selection and the rule's G = C·M.
constexpr std::string_view kApplierRule = R"(
/* Whether the toolface of u is defined (balcal::detail::toolface_defined): on u scaled by its
   largest component, squared, without hypot. */
@L@ int @P@toolface_defined(const @T@ u[3]) {
  @T@ largest, v[3], h2;
  int r;
  if (!(@ISFINITE@(u[0]) && @ISFINITE@(u[1]) && @ISFINITE@(u[2]))) return 0;
  largest = @FABS@(u[0]);
  if (@FABS@(u[1]) > largest) largest = @FABS@(u[1]);
  if (@FABS@(u[2]) > largest) largest = @FABS@(u[2]);
  if (!(largest > 0)) return 0;
  for (r = 0; r < 3; ++r) v[r] = u[r] / largest;
  h2 = v[0] * v[0] + v[1] * v[1];
  return h2 > @P@TOOLFACE_THRESHOLD_SQUARED * (h2 + v[2] * v[2]);
}

/* u on or counter-clockwise of the start edge k of sector k (within 180 deg). */
@L@ int @P@on_or_after(int k, @T@ ux, @T@ uy) {
  const @T@ cross = @P@sector_edges[k][0] * uy - @P@sector_edges[k][1] * ux;
  return cross > 0 || (cross == 0 && @P@sector_edges[k][0] * ux + @P@sector_edges[k][1] * uy > 0);
}

/* The sector of u = (ux, uy), without any angle (balcal::detail::quadrant_of for the four
   quadrants from 0 deg, else balcal::detail::sector_of_direction): sector g holds u when
   e_g x u >= 0 and e_(g+1) x u < 0, e_g the unit start edge of sector g. */
@L@ int @P@sector_of(@T@ ux, @T@ uy) {
  int g, after_start, after_end;
  if (@P@QUADRANTS) {
    if (uy > 0 || (uy == 0 && ux > 0)) return ux > 0 ? 0 : 1;
    return ux < 0 ? 2 : 3;
  }
  if (@G@ <= 1) return 0;
  after_start = @P@on_or_after(0, ux, uy);
  for (g = 0; g < @G@; ++g) {
    after_end = @P@on_or_after(g + 1 < @G@ ? g + 1 : 0, ux, uy);
    if (after_start && !after_end) return g;
    after_start = after_end;
  }
  return @G@ - 1;
}

/* G = C*M with the rule's matrix (balcal::Correction::apply and weights_of): the mean (or least
   squares) matrix; the sector's group matrix of u = mean*M; for the blend, within the band of an
   edge of the sector, (1 - nu)*C_g*M + nu*C_n*M with nu = 1/2 - |tan d|*BLEND_SLOPE, tan d =
   (e x u)/(e . u), C_n the sector across that edge. */
@L@ void @P@apply(@T@ c[@G@][3][3], @T@ mean[3][3], const @T@ m[3], @T@ out[3]) {
  @T@ u[3], other[3], nu = 0;
  int g, n = -1, side, k, r;
  @P@multiply(mean, m, u);
  if ((@P@RULE != @P@RULE_SECTOR && @P@RULE != @P@RULE_BLEND) || !@P@toolface_defined(u)) {
    for (r = 0; r < 3; ++r) out[r] = u[r];
    return;
  }
  g = @P@sector_of(u[0], u[1]);
  if (@P@RULE == @P@RULE_BLEND) {
    for (side = 0; side < 2; ++side) {
      @T@ ex, ey, cross, dot, tan_abs, v;
      k = side == 0 ? g : (g + 1) % @G@;
      ex = @P@sector_edges[k][0];
      ey = @P@sector_edges[k][1];
      cross = ex * u[1] - ey * u[0];
      dot = ex * u[0] + ey * u[1];
      if (!(dot > 0)) continue;
      tan_abs = @FABS@(cross) / dot;
      v = @HALF@ - tan_abs * @P@BLEND_SLOPE;
      if (!(v > 0)) continue;
      n = side == 0 ? (g + @G@ - 1) % @G@ : k;
      nu = v;
      break;
    }
  }
  @P@multiply(c[g], m, out);
  if (n < 0) return;
  @P@multiply(c[n], m, other);
  for (r = 0; r < 3; ++r) out[r] = out[r] + nu * (other[r] - out[r]);
}

)";

/// The attitude both solves start from (@START_OUT@): zero, no pass made.
constexpr std::string_view kApplierStartOut = R"(  out.inclination_deg = 0;
  out.toolface_deg = 0;
  out.status = @P@STATUS_ZERO_VECTOR;
  out.range = @P@RANGE_INSIDE;
  out.passes = 0;
  out.converged = 0;
)";

/// balcal::solve(CorrectionTable, M) up to its passes (kApplierPasses).
constexpr std::string_view kApplierSolve =
    R"(/* Reading to attitude (balcal::solve(CorrectionTable, M)): the first pass with the matrices at
   the middle of the table, then re-interpolated at the last inclination until two passes agree
   within STEP_TOLERANCE_DEG or MAX_PASSES are made. m: the raw reading (x, y, z) in UNIT. */
@L@ @P@attitude @P@solve(const @T@ m[3]) {
  @P@attitude out;
  @T@ c[@G@][3][3], mean[3][3], v[3], inclination, toolface, step;
  @T@ at = @P@inclinations_deg[0] +
          (@P@inclinations_deg[@P@SET_COUNT - 1] - @P@inclinations_deg[0]) / 2;
  int p, status, range;
@START_OUT@)";

/// The passes of both solves: @CORRECTION_AT@ the call of correction_at at inclination `at`,
/// @INDEPENDENT@ whether the matrices do not depend on the inclination.
constexpr std::string_view kApplierPasses = R"(  for (p = 1; p <= @P@MAX_PASSES; ++p) {
    range = @CORRECTION_AT@;
    @P@apply(c, mean, m, v);
    @P@solve_vector(v, &inclination, &toolface, &status);
    out.toolface_deg = toolface;
    out.status = status;
    out.range = range;
    out.passes = p;
    if (status == @P@STATUS_ZERO_VECTOR || status == @P@STATUS_NON_FINITE_INPUT) {
      out.inclination_deg = inclination;
      out.converged = 0;
      return out;
    }
    step = p == 1 ? 0 : @FABS@(inclination - out.inclination_deg);
    out.inclination_deg = inclination;
    out.converged = @INDEPENDENT@ || (p > 1 && step <= @P@STEP_TOLERANCE_DEG);
    if (out.converged) return out;
    at = inclination;
  }
  return out;
}
)";

/// Over temperature (balcal::TemperatureTable): the matrices of one temperature's row at an
/// inclination, then interpolated in temperature between the neighbouring rows.
constexpr std::string_view kApplierTemperature =
    R"(/* The matrices of temperature row `row` at an inclination (balcal::CorrectionTable::at): each
   group matrix interpolated linearly between the row's neighbouring sets, the end set's outside
   them. */
@L@ int @P@row_correction_at(int row, @T@ inclination_deg, @T@ c[@G@][3][3]) {
  const int n = @P@set_counts[row];
  int j = 0, range = @P@RANGE_INSIDE, g, r, k;
  @T@ w = 0;
  if (!(inclination_deg >= @P@inclinations_deg[row][0])) {
    range = (n == 1 && inclination_deg == @P@inclinations_deg[row][0]) ? @P@RANGE_INSIDE
                                                                       : @P@RANGE_CLAMPED_BELOW;
  } else if (inclination_deg >= @P@inclinations_deg[row][n - 1]) {
    j = n - 1;
    range = inclination_deg == @P@inclinations_deg[row][j] ? @P@RANGE_INSIDE
                                                           : @P@RANGE_CLAMPED_ABOVE;
  } else {
    while (@P@inclinations_deg[row][j + 1] <= inclination_deg) ++j;
    w = (inclination_deg - @P@inclinations_deg[row][j]) /
        (@P@inclinations_deg[row][j + 1] - @P@inclinations_deg[row][j]);
  }
  for (g = 0; g < @G@; ++g) {
    for (r = 0; r < 3; ++r) {
      for (k = 0; k < 3; ++k) {
        if (w == 0) {
          c[g][r][k] = @P@matrices[row][j][g][r][k];
        } else {
          c[g][r][k] =
              @P@matrices[row][j][g][r][k] * (1 - w) + @P@matrices[row][j + 1][g][r][k] * w;
        }
      }
    }
  }
  return range;
}

/* Where a temperature lies (balcal::TemperatureTable::locate): the rows T_lower <= t < T_lower+1
   and w = (t - T_lower) / (T_lower+1 - T_lower); the end row with w = 0 outside the grid.
   Precondition: t finite. */
@L@ int @P@locate_temperature(@T@ temperature_c, int* lower, @T@* weight) {
  int j = 0;
  *lower = 0;
  *weight = 0;
  if (temperature_c < @P@temperatures_c[0]) return @P@TEMPERATURE_CLAMPED_BELOW;
  if (temperature_c >= @P@temperatures_c[@P@TEMPERATURE_COUNT - 1]) {
    *lower = @P@TEMPERATURE_COUNT - 1;
    return temperature_c > @P@temperatures_c[@P@TEMPERATURE_COUNT - 1]
               ? @P@TEMPERATURE_CLAMPED_ABOVE : @P@TEMPERATURE_INSIDE;
  }
  while (@P@temperatures_c[j + 1] <= temperature_c) ++j;
  *lower = j;
  *weight = (temperature_c - @P@temperatures_c[j]) /
            (@P@temperatures_c[j + 1] - @P@temperatures_c[j]);
  return @P@TEMPERATURE_INSIDE;
}

)";

/// Piecewise linear in temperature (balcal::TemperatureTable::at).
constexpr std::string_view kApplierTemperatureLinear =
    R"(/* The matrices at (temperature, inclination) (balcal::TemperatureTable::at): the lower row's at
   the inclination, with weight > 0 blended linearly with the next row's; and their mean. */
@L@ int @P@correction_at(int lower, @T@ weight, @T@ inclination_deg, @T@ c[@G@][3][3],
                         @T@ mean[3][3]) {
  @T@ b[@G@][3][3];
  int range = @P@row_correction_at(lower, inclination_deg, c), range_b, g, r, k;
  if (weight != 0) {
    range_b = @P@row_correction_at(lower + 1, inclination_deg, b);
    for (g = 0; g < @G@; ++g) {
      for (r = 0; r < 3; ++r) {
        for (k = 0; k < 3; ++k) c[g][r][k] = c[g][r][k] * (1 - weight) + b[g][r][k] * weight;
      }
    }
    if (range == @P@RANGE_INSIDE) range = range_b;
  }
@MEAN@
)";

/// The least-squares polynomial in temperature (balcal::TemperatureTable::use_polynomial).
constexpr std::string_view kApplierTemperaturePolynomial =
    R"(/* The polynomial fit's weights of the rows at a temperature (balcal::TemperaturePolynomial::
   weights): l_j = sum_k x^k * TEMPERATURE_HAT[k][j], x = (t - TEMPERATURE_CENTRE_C) /
   TEMPERATURE_HALF_SPAN_C, t clamped to the grid. Precondition: t finite. */
@L@ void @P@temperature_weights(@T@ temperature_c, @T@ weights[@P@TEMPERATURE_COUNT]) {
  @T@ t = temperature_c, x, w;
  int j, k;
  if (t < @P@temperatures_c[0]) t = @P@temperatures_c[0];
  if (t > @P@temperatures_c[@P@TEMPERATURE_COUNT - 1]) t = @P@temperatures_c[@P@TEMPERATURE_COUNT - 1];
  x = (t - @P@TEMPERATURE_CENTRE_C) / @P@TEMPERATURE_HALF_SPAN_C;
  for (j = 0; j < @P@TEMPERATURE_COUNT; ++j) {
    w = 0;
    for (k = @P@TEMPERATURE_POLYNOMIAL_DEGREE; k >= 0; --k) w = w * x + @P@temperature_hat[k][j];
    weights[j] = w;
  }
}

/* The matrices at (temperature, inclination) with the polynomial fit (balcal::TemperatureTable::
   at): sum_j l_j * (row j at the inclination); and their mean. */
@L@ int @P@correction_at(const @T@ weights[@P@TEMPERATURE_COUNT], @T@ inclination_deg,
                         @T@ c[@G@][3][3], @T@ mean[3][3]) {
  @T@ b[@G@][3][3];
  int range = @P@RANGE_INSIDE, range_j, j, g, r, k;
  for (j = 0; j < @P@TEMPERATURE_COUNT; ++j) {
    range_j = @P@row_correction_at(j, inclination_deg, b);
    for (g = 0; g < @G@; ++g) {
      for (r = 0; r < 3; ++r) {
        for (k = 0; k < 3; ++k)
          c[g][r][k] = j == 0 ? b[g][r][k] * weights[0] : c[g][r][k] + weights[j] * b[g][r][k];
      }
    }
    if (range == @P@RANGE_INSIDE) range = range_j;
  }
@MEAN@
)";

/// balcal::solve(TemperatureTable, M, t) up to its passes (kApplierPasses).
constexpr std::string_view kApplierTemperatureSolve =
    R"(/* Reading and temperature to attitude (balcal::solve(TemperatureTable, M, t)): the temperature
   located once (clamped to the grid, temperature_range says so), then the passes of the table
   over inclination with the matrices at that temperature, from START_INCLINATION_DEG, until two
   passes agree within STEP_TOLERANCE_DEG or MAX_PASSES are made. m: the raw reading (x, y, z)
   in UNIT; temperature_c: the sensor temperature, degrees C. */
@L@ @P@attitude @P@solve(const @T@ m[3], @T@ temperature_c) {
  @P@attitude out;
  @T@ c[@G@][3][3], mean[3][3], v[3], inclination, toolface, step, weight@WEIGHTS_DECL@;
  @T@ at = @P@START_INCLINATION_DEG;
  int p, status, range, lower;
@START_OUT@  out.temperature_used_c = temperature_c;
  if (!@ISFINITE@(temperature_c)) {
    out.inclination_deg = (@T@)NAN;
    out.toolface_deg = (@T@)NAN;
    out.status = @P@STATUS_NON_FINITE_INPUT;
    out.range = @P@RANGE_EMPTY;
    out.temperature_range = @P@TEMPERATURE_NON_FINITE;
    return out;
  }
  out.temperature_range = @P@locate_temperature(temperature_c, &lower, &weight);
  if (out.temperature_range != @P@TEMPERATURE_INSIDE)
    out.temperature_used_c = @P@temperatures_c[lower];
@WEIGHTS@)";

void replace_all(std::string& s, std::string_view from, std::string_view to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
}

/// A literal that reads back to `v` in the scalar: shortest round-trip digits, "f" for float.
std::string literal(double v, FirmwareScalar scalar) {
  std::string s = scalar == FirmwareScalar::f32 ? fmt::format("{}", static_cast<float>(v))
                                                : fmt::format("{}", v);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  if (scalar == FirmwareScalar::f32) s += "f";
  return s;
}

template <class S>
struct Constants {
  static constexpr S deg_per_rad = S(180) / std::numbers::pi_v<S>;
  static constexpr S toolface_threshold = S(64) * std::numeric_limits<S>::epsilon();
};

/// The sector layout of `first` in the scalar S, as balcal::Correction::set_layout computes it:
/// the unit start edges, whether they are the four quadrants from 0°, the blend's slope ½/tan h.
template <class S>
struct HeaderLayout {
  std::array<std::array<S, 2>, balcal::max_design_groups> edges{};
  bool quadrants = false;
  S blend_slope = 0;
  S threshold_squared = balcal::toolface_threshold<S>() * balcal::toolface_threshold<S>();
};

template <class S>
HeaderLayout<S> layout_of(const balcal::Correction<double>& first, int groups) {
  HeaderLayout<S> l;
  const S origin = static_cast<S>(first.sector_origin_deg());
  const S width = S(360) / static_cast<S>(std::max(groups, 1));
  for (int g = 0; g < groups; ++g) {
    const balcal::SinCos<S> e = balcal::sincos_deg(origin + static_cast<S>(g) * width);
    l.edges[g] = {e.cos, e.sin};
  }
  l.quadrants = groups == 4 && l.edges[0][0] == S(1) && l.edges[0][1] == S(0) &&
                l.edges[1][0] == S(0) && l.edges[1][1] == S(1);
  if (first.rule() == balcal::CombineRule::blend) {
    l.blend_slope =
        S(0.5) / std::tan(balcal::deg_to_rad(static_cast<S>(first.blend_half_width_deg())));
  }
  return l;
}

bool is_identifier(std::string_view s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  for (char c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  }
  return true;
}

std::string ascii(std::string_view s) {
  std::string r;
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    r += (u < 0x20 || u > 0x7e || c == '*' || c == '\\') ? '?' : c;
  }
  return r;
}

}  // namespace

namespace {

/// The calibrations of one temperature (or of the file without a grid), in increasing
/// inclination.
struct FirmwareRow {
  double temperature_c = 0;
  std::vector<std::pair<double, const balcal::Correction<double>*>> sets;
};

}  // namespace

void write_firmware_header(std::ostream& out, const CalibrationFile& file,
                           FirmwareLanguage language, FirmwareScalar scalar,
                           std::string_view name) {
  if (!is_identifier(name))
    throw InputError("name", 0, "", fmt::format("'{}' is not a C identifier", name));
  const bool c = language == FirmwareLanguage::c;
  const bool f32 = scalar == FirmwareScalar::f32;
  const bool over_temperature = !file.temperature_grid_c.empty();
  const int polynomial_degree = over_temperature ? file.temperature_polynomial_degree : 0;
  std::unique_ptr<AppCorrectionTable> table;
  std::unique_ptr<AppTemperatureTable> temperature_table;
  std::vector<FirmwareRow> rows;
  const auto row_of = [](const AppCorrectionTable& t, double temperature_c) {
    FirmwareRow row{temperature_c, {}};
    for (int k = 0; k < t.size(); ++k)
      row.sets.emplace_back(t.inclination_deg(k), &t.correction(k));
    return row;
  };
  if (over_temperature) {
    temperature_table = make_temperature_table(file, "calibration");
    for (int k = 0; k < temperature_table->size(); ++k)
      rows.push_back(row_of(temperature_table->row(k), temperature_table->temperature_c(k)));
  } else {
    table = make_correction_table(file, "calibration");
    rows.push_back(row_of(*table, 0));
  }
  const balcal::Correction<double>& first = *rows.front().sets.front().second;
  int rule = 0;
  switch (first.rule()) {
    case balcal::CombineRule::mean: rule = 0; break;
    case balcal::CombineRule::sector: rule = 1; break;
    case balcal::CombineRule::least_squares: rule = 2; break;
    case balcal::CombineRule::blend: rule = 3; break;
    default:
      throw InputError(
          "format", 0, "",
          fmt::format("no firmware applier for the rule '{}'", balcal::to_string(first.rule())));
  }
  const int n = static_cast<int>(rows.front().sets.size());
  int max_sets = 0;
  bool independent_of_inclination = true;
  for (const FirmwareRow& row : rows) {
    max_sets = std::max(max_sets, static_cast<int>(row.sets.size()));
    independent_of_inclination = independent_of_inclination && row.sets.size() <= 1;
  }
  const int temperatures = static_cast<int>(rows.size());
  const int groups = rule == 2 ? 1 : first.group_count();
  const std::string type = f32 ? "float" : "double";
  const std::string p = c ? std::string(name) + "_" : "";
  const std::string macro = "BALCAL_" + std::string(name) + "_H";

  // --- comment block: unit and provenance ---
  out << "/* Correction table generated by balcal " << ascii(file.balcal_version)
      << " calibrate. Do not edit: regenerate instead.\n";
  if (over_temperature) {
    std::string grid;
    for (const FirmwareRow& row : rows)
      grid += (grid.empty() ? "" : ", ") + format_shortest(row.temperature_c);
    out << " * Method: " << ascii(file.method) << " (rule: " << ascii(file.rule) << "), "
        << temperatures << " calibration temperatures (" << grid << " degC), up to " << max_sets
        << (max_sets == 1 ? " calibration set" : " calibration sets") << " each, " << type << ".\n";
  } else {
    out << " * Method: " << ascii(file.method) << " (rule: " << ascii(file.rule) << "), " << n
        << (n == 1 ? " calibration set" : " calibration sets") << ", " << type << ".\n";
  }
  out << " * Unit of the raw readings M = (ax, ay, az): " << ascii(file.unit) << "\n";
  out << " * Serial: " << ascii(file.serial.empty() ? "(none)" : file.serial) << "; created "
      << ascii(file.created_utc) << ".\n";
  for (const CalibrationFileSource& s : file.sources)
    out << " * Source: " << ascii(s.file) << " sha256 " << ascii(s.sha256) << "\n";
  if (over_temperature) {
    out << " * Use: " << p << "attitude a = " << p
        << "solve(m, temperature_c);\n"
           " * with m[3] the raw reading in the unit above, temperature_c in degrees C.\n"
           " * Inclination (0 to 180) and toolface ([0, 360), only when status is OK) in degrees.\n"
           " * At each calibration temperature the matrices are interpolated linearly in\n"
           " * inclination between its calibration sets (the end set's outside them, range says\n"
        << (polynomial_degree == 0
                ? " * so), between two calibration temperatures linearly in temperature (the end\n"
                  " * temperature's outside the grid, temperature_range says so), solved\n"
                : " * so), then combined over all calibration temperatures by the least-squares\n"
                  " * polynomial in temperature of degree TEMPERATURE_POLYNOMIAL_DEGREE (at the "
                  "end\n"
                  " * temperature outside the grid, temperature_range says so), solved\n")
        << " * iteratively; as balcal::solve(TemperatureTable, M, t) and `balcal apply --cal\n"
           " * FILE`. Row-major.\n"
           " */\n";
  } else {
    out << " * Use: " << p << "attitude a = " << p
        << "solve(m); with m[3] the raw reading in the unit above.\n"
           " * Inclination (0 to 180) and toolface ([0, 360), only when status is OK) in "
           "degrees.\n"
           " * The matrices are interpolated linearly in inclination between the calibration\n"
           " * sets (the end set's outside them, range says so), solved iteratively; as\n"
           " * balcal::solve(CorrectionTable, M) and `balcal apply --cal FILE`. Row-major.\n"
           " */\n";
  }
  if (c) {
    out << "#ifndef " << macro << "\n#define " << macro << "\n\n#include <math.h>\n\n";
  } else {
    out << "#pragma once\n\n#include <cmath>\n\nnamespace " << name << " {\n\n";
  }

  // --- constants ---
  const std::string storage = c ? "static const " : "inline constexpr ";
  std::array<std::array<std::string, 2>, balcal::max_design_groups> edges;
  const auto constant = [&](std::string_view id, const std::string& value, std::string_view t) {
    if (c) {
      out << "#define " << p << id << " (" << value << ")\n";
    } else {
      out << "inline constexpr " << t << " " << id << " = " << value << ";\n";
    }
  };
  if (over_temperature) {
    constant("TEMPERATURE_COUNT", std::to_string(temperatures), "int");
    constant("MAX_SET_COUNT", std::to_string(max_sets), "int");
  } else {
    constant("SET_COUNT", std::to_string(n), "int");
  }
  constant("GROUP_COUNT", std::to_string(groups), "int");
  constant("RULE_MEAN", "0", "int");
  constant("RULE_SECTOR", "1", "int");
  constant("RULE_LEAST_SQUARES", "2", "int");
  constant("RULE_BLEND", "3", "int");
  constant("RULE", std::to_string(rule), "int");
  // The sector layout as balcal::Correction::set_layout computes it in the scalar.
  const auto write_layout = [&](const auto& l) {
    constant("QUADRANTS", l.quadrants ? "1" : "0", "int");
    constant("BLEND_SLOPE", literal(l.blend_slope, scalar), type);
    constant("TOOLFACE_THRESHOLD_SQUARED", literal(l.threshold_squared, scalar), type);
    for (int g = 0; g < groups; ++g) {
      edges[g] = {literal(l.edges[g][0], scalar), literal(l.edges[g][1], scalar)};
    }
  };
  constant("STATUS_OK", "0", "int");
  constant("STATUS_TOOLFACE_UNDEFINED", "1", "int");
  constant("STATUS_ZERO_VECTOR", "2", "int");
  constant("STATUS_NON_FINITE_INPUT", "3", "int");
  constant("RANGE_INSIDE", "0", "int");
  constant("RANGE_CLAMPED_BELOW", "1", "int");
  constant("RANGE_CLAMPED_ABOVE", "2", "int");
  if (over_temperature) {
    constant("RANGE_EMPTY", "3", "int");
    constant("TEMPERATURE_INSIDE", "0", "int");
    constant("TEMPERATURE_CLAMPED_BELOW", "1", "int");
    constant("TEMPERATURE_CLAMPED_ABOVE", "2", "int");
    constant("TEMPERATURE_NON_FINITE", "3", "int");
    constant("INDEPENDENT_OF_INCLINATION", independent_of_inclination ? "1" : "0", "int");
    if (polynomial_degree > 0)
      constant("TEMPERATURE_POLYNOMIAL_DEGREE", std::to_string(polynomial_degree), "int");
  }
  constant("MAX_PASSES", std::to_string(balcal::default_table_max_passes), "int");
  // balcal::TemperatureTable::mid_inclination_deg in the scalar: the middle of all rows' spans.
  const auto start_inclination = [&](auto zero) {
    using S = decltype(zero);
    S lo = static_cast<S>(rows.front().sets.front().first);
    S hi = static_cast<S>(rows.front().sets.back().first);
    for (const FirmwareRow& row : rows) {
      lo = std::min(lo, static_cast<S>(row.sets.front().first));
      hi = std::max(hi, static_cast<S>(row.sets.back().first));
    }
    return lo + (hi - lo) / S(2);
  };
  // balcal::TemperaturePolynomial of the grid in the scalar: its centre, half span and hat matrix.
  std::vector<std::vector<std::string>> hat;
  const auto write_polynomial = [&](auto zero) {
    using S = decltype(zero);
    std::array<S, max_calibration_temperatures> grid{};
    for (int t = 0; t < temperatures; ++t)
      grid[static_cast<std::size_t>(t)] =
          static_cast<S>(rows[static_cast<std::size_t>(t)].temperature_c);
    balcal::TemperaturePolynomial<S, max_calibration_temperatures> fit;
    fit.fit(grid, temperatures, polynomial_degree);
    constant("TEMPERATURE_CENTRE_C", literal(fit.centre_c, scalar), type);
    constant("TEMPERATURE_HALF_SPAN_C", literal(fit.half_span_c, scalar), type);
    for (int k = 0; k <= polynomial_degree; ++k) {
      hat.emplace_back();
      for (int t = 0; t < temperatures; ++t)
        hat.back().push_back(
            literal(fit.hat[static_cast<std::size_t>(k)][static_cast<std::size_t>(t)], scalar));
    }
  };
  if (polynomial_degree > 0) {
    if (f32) {
      write_polynomial(0.0f);
    } else {
      write_polynomial(0.0);
    }
  }
  // The constants of the rule and the solve, computed in the scalar S (float or double).
  const auto write_scalar_constants = [&](auto zero) {
    using S = decltype(zero);
    constant("DEG_PER_RAD", literal(Constants<S>::deg_per_rad, scalar), type);
    constant("TOOLFACE_THRESHOLD", literal(Constants<S>::toolface_threshold, scalar), type);
    constant("STEP_TOLERANCE_DEG", literal(balcal::table_step_tolerance_deg<S>(), scalar), type);
    if (over_temperature)
      constant("START_INCLINATION_DEG", literal(start_inclination(zero), scalar), type);
    constant("SECTOR_ORIGIN_DEG", literal(static_cast<S>(first.sector_origin_deg()), scalar), type);
    constant("SECTOR_WIDTH_DEG", literal(S(360) / static_cast<S>(groups), scalar), type);
    write_layout(layout_of<S>(first, groups));
  };
  if (f32) {
    write_scalar_constants(0.0f);
  } else {
    write_scalar_constants(0.0);
  }

  // --- data ---
  out << "\n/* Per group, the unit start edge (cos, sin) of its sector (sector and blend rules). "
         "*/\n";
  out << storage << type << " " << p << "sector_edges[" << groups << "][2] = {";
  for (int g = 0; g < groups; ++g)
    out << (g ? ", " : "") << "{" << edges[g][0] << ", " << edges[g][1] << "}";
  out << "};\n";
  // The group matrices of one set, "    {{...}, {...}, {...}},\n" per group, `indent` before.
  const auto write_set_matrices = [&](const balcal::Correction<double>& corr,
                                      const std::string& indent) {
    for (int g = 0; g < groups; ++g) {
      const balcal::Matrix3<double>& m = rule == 2 ? corr.matrix() : corr.group_matrix(g);
      out << indent << "{";
      for (int r = 0; r < 3; ++r) {
        out << (r ? ", " : "") << "{";
        for (int col = 0; col < 3; ++col) out << (col ? ", " : "") << literal(m(r, col), scalar);
        out << "}";
      }
      out << "},\n";
    }
  };
  if (over_temperature) {
    out << "\n/* Calibration temperatures, degrees C, increasing. */\n";
    out << storage << type << " " << p << "temperatures_c[" << temperatures << "] = {";
    for (int t = 0; t < temperatures; ++t)
      out << (t ? ", " : "") << literal(rows[static_cast<std::size_t>(t)].temperature_c, scalar);
    out << "};\n";
    if (polynomial_degree > 0) {
      out << "/* The polynomial fit's hat matrix H[k][j]: row j's weight at temperature t is\n"
             "   sum_k x^k * H[k][j], x = (t - TEMPERATURE_CENTRE_C) / TEMPERATURE_HALF_SPAN_C. "
             "*/\n";
      out << storage << type << " " << p << "temperature_hat[" << polynomial_degree + 1 << "]["
          << temperatures << "] = {\n";
      for (const std::vector<std::string>& row : hat) {
        out << "  {";
        for (std::size_t t = 0; t < row.size(); ++t) out << (t ? ", " : "") << row[t];
        out << "},\n";
      }
      out << "};\n";
    }
    out << "/* Per temperature, its number of calibration sets. */\n";
    out << storage << "int " << p << "set_counts[" << temperatures << "] = {";
    for (int t = 0; t < temperatures; ++t)
      out << (t ? ", " : "") << rows[static_cast<std::size_t>(t)].sets.size();
    out << "};\n";
    out << "/* Per temperature, the calibration inclinations of its sets, degrees, increasing\n"
           "   (past its set count the last one repeated). */\n";
    out << storage << type << " " << p << "inclinations_deg[" << temperatures << "][" << max_sets
        << "] = {\n";
    for (const FirmwareRow& row : rows) {
      out << "  {";
      for (int k = 0; k < max_sets; ++k) {
        const auto& set =
            row.sets[std::min<std::size_t>(static_cast<std::size_t>(k), row.sets.size() - 1)];
        out << (k ? ", " : "") << literal(set.first, scalar);
      }
      out << "},\n";
    }
    out << "};\n";
    out << "/* Per temperature and set, the group matrices C_g (least squares: the one matrix),\n"
           "   row-major (past its set count the last set repeated). */\n";
    out << storage << type << " " << p << "matrices[" << temperatures << "][" << max_sets << "]["
        << groups << "][3][3] = {\n";
    for (const FirmwareRow& row : rows) {
      out << "  { /* " << format_shortest(row.temperature_c) << " degC */\n";
      for (int k = 0; k < max_sets; ++k) {
        const auto& set =
            row.sets[std::min<std::size_t>(static_cast<std::size_t>(k), row.sets.size() - 1)];
        out << "    { /* set " << k << ": Ic = " << format_shortest(set.first) << " deg */\n";
        write_set_matrices(*set.second, "      ");
        out << "    },\n";
      }
      out << "  },\n";
    }
    out << "};\n\n";
  } else {
    out << "\n/* Calibration inclinations of the sets, degrees, increasing. */\n";
    out << storage << type << " " << p << "inclinations_deg[" << n << "] = {";
    for (int k = 0; k < n; ++k)
      out << (k ? ", " : "") << literal(table->inclination_deg(k), scalar);
    out << "};\n";
    out << "/* Per set, the group matrices C_g (least squares: the one matrix), row-major. */\n";
    out << storage << type << " " << p << "matrices[" << n << "][" << groups << "][3][3] = {\n";
    for (int k = 0; k < n; ++k) {
      out << "  { /* set " << k << ": Ic = " << format_shortest(table->inclination_deg(k))
          << " deg */\n";
      write_set_matrices(table->correction(k), "    ");
      out << "  },\n";
    }
    out << "};\n\n";
  }
  if (over_temperature) {
    out << "/* The attitude of one reading; status: STATUS_*, range: RANGE_* of the last pass,\n"
           "   temperature_range: TEMPERATURE_*, temperature_used_c: the temperature the matrices\n"
           "   were interpolated at (the end temperature's when clamped), degrees C. */\n"
           "typedef struct {\n  "
        << type << " inclination_deg;\n  " << type
        << " toolface_deg;\n  int status;\n  int range;\n  int passes;\n  int converged;\n"
           "  int temperature_range;\n  "
        << type << " temperature_used_c;\n} " << p << "attitude;\n";
  } else {
    out << "/* The attitude of one reading; status: STATUS_*, range: RANGE_* of the last pass. */\n"
           "typedef struct {\n  "
        << type << " inclination_deg;\n  " << type
        << " toolface_deg;\n  int status;\n  int range;\n  int passes;\n  int converged;\n} " << p
        << "attitude;\n";
  }

  std::string code(kApplierVector);
  code += over_temperature ? kApplierTemperature : kApplierInclination;
  if (over_temperature)
    code += polynomial_degree > 0 ? kApplierTemperaturePolynomial : kApplierTemperatureLinear;
  code += kApplierRule;
  code += over_temperature ? kApplierTemperatureSolve : kApplierSolve;
  code += kApplierPasses;
  replace_all(code, "@MEAN@", kApplierMean);
  replace_all(code, "@START_OUT@", kApplierStartOut);
  replace_all(code, "@CORRECTION_AT@",
              !over_temperature        ? "@P@correction_at(at, c, mean)"
              : polynomial_degree == 0 ? "@P@correction_at(lower, weight, at, c, mean)"
                                       : "@P@correction_at(weights, at, c, mean)");
  replace_all(code, "@WEIGHTS_DECL@",
              polynomial_degree == 0 ? "" : ", weights[@P@TEMPERATURE_COUNT]");
  replace_all(code, "@WEIGHTS@",
              polynomial_degree == 0 ? "" : "  @P@temperature_weights(temperature_c, weights);\n");
  replace_all(code, "@INDEPENDENT@",
              over_temperature ? "@P@INDEPENDENT_OF_INCLINATION" : "@P@SET_COUNT <= 1");
  replace_all(code, "@T@", type);
  replace_all(code, "@P@", p);
  replace_all(code, "@L@", c ? "static inline" : "inline");
  replace_all(code, "@G@", c ? p + "GROUP_COUNT" : "GROUP_COUNT");
  const std::string fs = f32 ? "f" : "";
  replace_all(code, "@ATAN2@", c ? "atan2" + fs : "std::atan2");
  replace_all(code, "@HYPOT@", c ? "hypot" + fs : "std::hypot");
  replace_all(code, "@HALF@", f32 ? "0.5f" : "0.5");
  replace_all(code, "@FABS@", c ? "fabs" + fs : "std::fabs");
  replace_all(code, "@ISFINITE@", c ? "isfinite" : "std::isfinite");
  out << code;
  if (c) {
    out << "\n#endif /* " << macro << " */\n";
  } else {
    out << "\n}  // namespace " << name << "\n";
  }
}

}  // namespace balcal::app
