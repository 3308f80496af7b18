// No heap on the core's paths: calibrate (every design, LS included, and the failure paths),
// apply (sector and blend rules included), solve_attitude_deg and ErrorAccumulator, the angle
// helpers, the correction and temperature tables, in float and double. Built twice: as
// test_no_malloc, and as test_no_malloc_noexcept with -fno-exceptions (tests/CMakeLists.txt,
// which defines BALCAL_NOEXCEPT_BUILD there), so that the same calls are also checked to build
// and run without exceptions.
//
// Eigen's EIGEN_RUNTIME_NO_MALLOC check is an eigen_assert, which compiles out under NDEBUG (the
// Release preset). So eigen_assert is routed here to a recorder that works in every build type:
// a failed assertion inside Eigen (a forbidden heap allocation, or any other) is counted with its
// expression, file and line, and the test reports it. Replacing global operator new as well
// catches allocations outside Eigen. The probes themselves are tested first.

#if defined(BALCAL_NOEXCEPT_BUILD) && (defined(__cpp_exceptions) || defined(__EXCEPTIONS))
#error "the noexcept build of this test must be compiled with -fno-exceptions"
#endif

#define EIGEN_RUNTIME_NO_MALLOC

namespace no_malloc_probe {
void record_eigen_assert(const char* expression, const char* file, int line) noexcept;
}  // namespace no_malloc_probe

#define eigen_assert(x) \
  ((x) ? static_cast<void>(0) : ::no_malloc_probe::record_eigen_assert(#x, __FILE__, __LINE__))

#include <catch2/catch.hpp>

#include <array>
#include <cstdlib>
#include <limits>
#include <new>
#include <span>
#include <sstream>
#include <string>

#include "balcal/balcal.hpp"
#include "core_test_support.hpp"

namespace no_malloc_probe {

int eigen_failures = 0;
const char* first_expression = nullptr;
const char* first_file = nullptr;
int first_line = 0;
/// What the core was doing (a string literal or a design name: setting it does not allocate).
const char* phase = "";
const char* detail = "";
const char* first_phase = nullptr;
const char* first_detail = nullptr;

bool counting_new = false;
int new_calls = 0;

void record_eigen_assert(const char* expression, const char* file, int line) noexcept {
  if (eigen_failures++ == 0) {
    first_expression = expression;
    first_file = file;
    first_line = line;
    first_phase = phase;
    first_detail = detail;
  }
}

void reset() noexcept {
  eigen_failures = 0;
  first_expression = nullptr;
  first_file = nullptr;
  first_line = 0;
  first_phase = nullptr;
  first_detail = nullptr;
  phase = "";
  detail = "";
  new_calls = 0;
}

/// Forbids Eigen's heap and counts operator new for its lifetime; no Catch2 macro may run inside.
class Scope {
 public:
  Scope() noexcept {
    Eigen::internal::set_is_malloc_allowed(false);
    counting_new = true;
  }
  ~Scope() {
    counting_new = false;
    Eigen::internal::set_is_malloc_allowed(true);
  }
  Scope(const Scope&) = delete;
  Scope& operator=(const Scope&) = delete;
};

std::string report() {
  std::ostringstream s;  // not std::string operator+: GCC 12 -O3 gives a false -Wrestrict there
  s << "Eigen assertion failures: " << eigen_failures << ", operator new calls: " << new_calls;
  if (first_expression != nullptr) {
    s << "\nfirst: " << first_expression << "\n  at " << first_file << ':' << first_line
      << "\n  during: " << first_phase << ' ' << first_detail;
  }
  return s.str();
}

}  // namespace no_malloc_probe

// Counting replacements of the global (non-aligned) allocation functions. The whole set is
// replaced, so that no runtime's own form (e.g. AddressSanitizer's nothrow new) is paired with
// these deletes.
namespace no_malloc_probe {
inline void* counted_malloc(std::size_t size) noexcept {
  if (counting_new) ++new_calls;
  return std::malloc(size == 0 ? 1 : size);
}
}  // namespace no_malloc_probe

namespace no_malloc_probe {
/// A failed allocation: std::bad_alloc, or without exceptions the end of the test (Eigen then
/// signals a failed allocation by asking for SIZE_MAX bytes).
[[noreturn]] inline void out_of_memory() {
#if defined(__cpp_exceptions)
  throw std::bad_alloc();
#else
  std::abort();
#endif
}
}  // namespace no_malloc_probe

void* operator new(std::size_t size) {
  if (void* p = no_malloc_probe::counted_malloc(size)) return p;
  no_malloc_probe::out_of_memory();
}
void* operator new[](std::size_t size) {
  if (void* p = no_malloc_probe::counted_malloc(size)) return p;
  no_malloc_probe::out_of_memory();
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return no_malloc_probe::counted_malloc(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return no_malloc_probe::counted_malloc(size);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace {

using balcal::Vector3;

/// Everything a run produces, checked after the scope closes.
template <class S>
struct Outcome {
  std::array<balcal::CalibrationStatus, 20> statuses{};
  int calibrations = 0;
  int applied = 0;
  int ok_attitudes = 0;
  int prepared_same = 0;  ///< calibrate(PreparedDesign) gave calibrate(Design)'s matrix
  int twins = 0;          ///< with_rule_of() gave a correction
  balcal::AttitudeStatus nan_status{};   ///< solve_attitude_deg of a non-finite reading
  balcal::AttitudeStatus zero_status{};  ///< solve_attitude_deg of the zero vector
  balcal::ErrorStats<S> stats{};
};

template <class S>
void record(Outcome<S>& out, const balcal::CalibrationResult<S>& r) noexcept {
  out.statuses[static_cast<std::size_t>(out.calibrations++)] = r.status;
}

/// The core calls under test. No Catch2 macro and nothing that allocates by design in here.
template <class S>
void run_core(Outcome<S>& out) noexcept {
  const S ic = S(0.612);
  const balcal_test::AffineSensor sensor = balcal_test::random_affine_sensor(9, 5.0);

  std::array<balcal::Position<S>, 24> mixed{};
  for (int i = 0; i < 24; ++i) {
    mixed[static_cast<std::size_t>(i)] = {i < 12 ? S(1.206) : S(3.006), S(15) * static_cast<S>(i)};
  }
  const std::array<balcal::Design<S>, 10> designs = {
      balcal::tc_design<S>(),
      balcal::bc_design(ic),
      balcal::abc_design(ic),
      balcal::eabc_mean_design(ic),
      balcal::eabc_design(ic),
      balcal::ls_design(ic),
      balcal::ls_design<S>(std::span<const balcal::Position<S>>(mixed)),
      // 24 triplets 5° apart: condition 6439, within float's default limit of 8.4e4.
      balcal::equiangular_design(S(5.004), 72, S(0.5), 3, balcal::CombineRule::sector),
      balcal::equiangular_design(S(5.004), 72, S(0.5), 72, balcal::CombineRule::least_squares),
      balcal::eabc_blend_design(ic),
  };

  for (const balcal::Design<S>& d : designs) {
    no_malloc_probe::detail = d.name;
    no_malloc_probe::phase = "readings_of";
    const auto readings = balcal_test::readings_of(d, sensor);
    no_malloc_probe::phase = "calibrate";
    const balcal::CalibrationResult<S> r = balcal::calibrate(d, readings.span());
    record(out, r);
    if (!r.ok()) continue;
    const balcal::Correction<S>& c = *r.correction;
    no_malloc_probe::phase = "PreparedDesign, calibrate(prepared)";
    const balcal::PreparedDesign<S> prepared(d);
    const balcal::CalibrationResult<S> again = balcal::calibrate(prepared, readings.span());
    if (again.ok() && again.correction->matrix() == c.matrix()) ++out.prepared_same;
    no_malloc_probe::phase = "with_rule_of";
    if (c.with_rule_of(designs[4]).has_value()) ++out.twins;
    balcal::ErrorAccumulator<S> acc;
    for (int k = 0; k <= 72; ++k) {
      const S t = S(5) * static_cast<S>(k);
      no_malloc_probe::phase = "apply";
      const Vector3<S> g = c.apply(sensor.reading_deg(ic, t));
      ++out.applied;
      no_malloc_probe::phase = "solve_attitude_deg, solve_attitude_rad";
      const balcal::AttitudeDeg<S> a = balcal::solve_attitude_deg<S>(g);
      if (a.status == balcal::AttitudeStatus::ok) ++out.ok_attitudes;
      (void)balcal::solve_attitude_rad<S>(g);
      no_malloc_probe::phase = "toolface_error_deg, wrap_deg_180, sincos_deg";
      (void)balcal::toolface_error_deg(a.toolface_deg, t);
      (void)balcal::wrap_deg_180(t - S(400));
      (void)balcal::sincos_deg(t);
      no_malloc_probe::phase = "ErrorAccumulator::add";
      acc.add(ic, t, a);
      no_malloc_probe::phase = "sector_of";
      (void)c.sector_of(sensor.reading_deg(ic, t));
      no_malloc_probe::phase = "weights_of, matrix_for";
      (void)c.weights_of(sensor.reading_deg(ic, t));
      (void)c.matrix_for(sensor.reading_deg(ic, t));
    }
    no_malloc_probe::phase = "ErrorAccumulator::result";
    out.stats = acc.result();
  }

  // The averager, and failure paths (they build a status, not a matrix, but still run the SVDs).
  no_malloc_probe::phase = "ReadingAverager and failure paths";
  no_malloc_probe::detail = "";
  balcal::ReadingAverager<S> avg;
  const balcal::Design<S> eabc = balcal::eabc_mean_design(ic);
  const auto readings = balcal_test::readings_of(eabc, sensor);
  for (int i = 0; i < eabc.position_count; ++i) {
    for (int k = 0; k < 4; ++k) avg.add(i, readings.values[static_cast<std::size_t>(i)]);
  }
  record(out, avg.calibrate(eabc));
  balcal::CalibrationLimits<S> strict;
  strict.max_condition = S(10);
  record(out, balcal::calibrate(eabc, readings.span(), strict));
  record(out, balcal::calibrate(designs[5], balcal_test::readings_of(designs[5], sensor).span(),
                                strict));
  const balcal::Design<S> vertical = balcal::ls_design(S(0));
  record(out, balcal::calibrate(vertical, balcal_test::readings_of(vertical, sensor).span()));
  (void)balcal::solve_attitude_rad<S>(Vector3<S>(S(0), S(0), S(1)));
  // An invalid design (7 positions cannot form triplets), a count that does not match the
  // design, a non-finite reading, an averager with a position missing, and the attitude of a
  // non-finite and of a zero vector.
  const balcal::Design<S> invalid = balcal::equiangular_design(S(5.004), 7, S(0), 3);
  record(out, balcal::calibrate(invalid, balcal_test::readings_of(invalid, sensor).span()));
  record(out, balcal::calibrate(eabc, readings.span().first(5)));
  auto bad = readings;
  bad.values[3].x() = std::numeric_limits<S>::quiet_NaN();
  record(out, balcal::calibrate(eabc, bad.span()));
  balcal::ReadingAverager<S> partial;
  for (int i = 0; i < 11; ++i) (void)partial.add(i, readings.values[static_cast<std::size_t>(i)]);
  (void)partial.add(99, readings.values[0]);  // out of range: ignored
  record(out, partial.calibrate(eabc));
  out.nan_status = balcal::solve_attitude_deg<S>(bad.values[3]).status;
  out.zero_status = balcal::solve_attitude_deg<S>(Vector3<S>::Zero()).status;
}

}  // namespace

TEST_CASE("the no-malloc probes detect an allocation in this build type", "[no_malloc]") {
  no_malloc_probe::reset();
  double total = -1;
  {
    no_malloc_probe::Scope scope;
    Eigen::MatrixXd heap(8, 8);  // a dynamic Eigen matrix allocates
    heap.setZero();
    total = heap.sum();
  }
  CHECK(total == 0.0);
  INFO(no_malloc_probe::report());
  CHECK(no_malloc_probe::eigen_failures >= 1);
  REQUIRE(no_malloc_probe::first_expression != nullptr);
  CHECK(std::string(no_malloc_probe::first_expression).find("heap allocation is forbidden") !=
        std::string::npos);

  no_malloc_probe::reset();
  {
    no_malloc_probe::Scope scope;
    static void* volatile sink;
    sink = ::operator new(32);
    ::operator delete(sink);
  }
  CHECK(no_malloc_probe::new_calls == 1);
  // Outside the scope Eigen may allocate again.
  no_malloc_probe::reset();
  Eigen::MatrixXf after(4, 4);
  after.setOnes();
  CHECK(after.sum() == 16.0f);
  CHECK(no_malloc_probe::eigen_failures == 0);
  CHECK(Eigen::internal::is_malloc_allowed());
}

TEMPLATE_TEST_CASE("calibrate, apply, solve and accumulate without heap", "[no_malloc]", float,
                   double) {
  using S = TestType;
  Outcome<S> out;
  no_malloc_probe::reset();
  {
    no_malloc_probe::Scope scope;
    run_core(out);
  }
  INFO(no_malloc_probe::report());
  CHECK(no_malloc_probe::eigen_failures == 0);
  CHECK(no_malloc_probe::new_calls == 0);
  CHECK(Eigen::internal::is_malloc_allowed());

  // The calls did their work: every design calibrated, every point applied and solved.
  using balcal::CalibrationStatus;
  REQUIRE(out.calibrations == 18);
  for (int i = 0; i < 10; ++i) {
    INFO("design " << i << ": " << balcal::to_string(out.statuses[static_cast<std::size_t>(i)]));
    CHECK(out.statuses[static_cast<std::size_t>(i)] == CalibrationStatus::ok);
  }
  CHECK(out.statuses[10] == CalibrationStatus::ok);
  CHECK(out.statuses[11] == CalibrationStatus::ill_conditioned_group);
  CHECK(out.statuses[12] == CalibrationStatus::ill_conditioned_group);
  CHECK(out.statuses[13] == CalibrationStatus::ill_conditioned_group);
  CHECK(out.statuses[14] == CalibrationStatus::invalid_design);
  CHECK(out.statuses[15] == CalibrationStatus::reading_count_mismatch);
  CHECK(out.statuses[16] == CalibrationStatus::non_finite_reading);
  CHECK(out.statuses[17] == CalibrationStatus::missing_reading);
  CHECK(out.nan_status == balcal::AttitudeStatus::non_finite_input);
  CHECK(out.zero_status == balcal::AttitudeStatus::zero_vector);
  CHECK(out.prepared_same == 10);
  CHECK(out.twins == 4);  // ABC, EABC-mean, EABC and EABC-blend have EABC's four groups
  CHECK(out.applied >= 9 * 73);
  CHECK(out.ok_attitudes == out.applied);
  CHECK(out.stats.point_count == 73);
  CHECK(out.stats.toolface_error_deg.count == 73);
}

TEMPLATE_TEST_CASE("correction_from_matrices, CorrectionTable and solve(table, M) without heap",
                   "[no_malloc]", float, double) {
  using S = TestType;
  using balcal::Vector3;
  const balcal_test::AffineSensor sensor = balcal_test::random_affine_sensor(11, 2.5);
  // Calibrated outside the scope (calibrate is covered above); stored and rebuilt inside it.
  std::array<balcal::Correction<S>, 3> sets{};
  const std::array<S, 3> ics{S(0.612), S(2), S(5)};
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const balcal::Design<S> d = balcal::eabc_design<S>(ics[k]);
    const auto r = balcal::calibrate<S>(d, balcal_test::readings_of<S>(d, sensor).span());
    REQUIRE(r.ok());
    sets[k] = *r.correction;
  }
  int rebuilt = 0;
  int solved = 0;
  int converged = 0;
  S sum = 0;
  no_malloc_probe::reset();
  {
    no_malloc_probe::Scope scope;
    no_malloc_probe::phase = "correction table";
    balcal::CorrectionTable<S, 4> table;
    for (std::size_t k = 0; k < sets.size(); ++k) {
      const auto r = balcal::correction_from_matrices(balcal::detail::stored_matrices_of(sets[k]));
      if (r.ok() && table.add(ics[k], *r.correction) == balcal::TableStatus::ok) ++rebuilt;
    }
    for (int k = 0; k < 36; ++k) {
      const S tf = S(10) * static_cast<S>(k);
      const Vector3<S> m = sensor.reading_deg<S>(S(0.3) + S(0.2) * static_cast<S>(k), tf);
      const balcal::TableAttitude<S> a = balcal::solve(table, m);
      solved += a.toolface_valid() ? 1 : 0;
      converged += a.converged ? 1 : 0;
      sum += a.inclination_deg;
    }
  }
  INFO(no_malloc_probe::report());
  CHECK(no_malloc_probe::eigen_failures == 0);
  CHECK(no_malloc_probe::new_calls == 0);
  CHECK(rebuilt == 3);
  CHECK(solved == 36);
  CHECK(converged == 36);
  CHECK(std::isfinite(sum));
}

TEMPLATE_TEST_CASE("TemperatureTable and solve(table, M, t) without heap", "[no_malloc]", float,
                   double) {
  using S = TestType;
  using balcal::Vector3;
  const balcal_test::ThermalSensor sensor = balcal_test::random_thermal_sensor(11, 2.5);
  // Calibrated outside the scope (calibrate is covered above); tabled and solved inside it.
  const std::array<S, 3> temperatures{S(25), S(90), S(150)};
  const std::array<S, 2> ics{S(0.612), S(5)};
  std::array<balcal::Correction<S>, 6> sets{};
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const balcal::Design<S> d = balcal::eabc_design<S>(ics[k % 2]);
    const auto at_t = sensor.at(static_cast<double>(temperatures[k / 2]));
    const auto r = balcal::calibrate<S>(d, balcal_test::readings_of<S>(d, at_t).span());
    REQUIRE(r.ok());
    sets[k] = *r.correction;
  }
  int added = 0;
  int solved = 0;
  int inside = 0;
  int solved_polynomial = 0;
  S sum = 0;
  no_malloc_probe::reset();
  {
    no_malloc_probe::Scope scope;
    no_malloc_probe::phase = "temperature table";
    balcal::TemperatureTable<S, 4, 3> table;
    for (std::size_t k = 0; k < sets.size(); ++k) {
      if (table.add(temperatures[k / 2], ics[k % 2], sets[k]) == balcal::TemperatureTableStatus::ok)
        ++added;
    }
    for (int k = 0; k < 36; ++k) {
      const S tf = S(10) * static_cast<S>(k);
      const S tc = S(10) + S(5) * static_cast<S>(k);  // 10…185 °C: clamped at both ends
      const Vector3<S> m = sensor.at(static_cast<double>(tc))
                               .reading_deg<S>(S(0.5) + S(0.1) * static_cast<S>(k), tf);
      const balcal::TemperatureTableAttitude<S> a = balcal::solve(table, m, tc);
      solved += a.toolface_valid() ? 1 : 0;
      inside += a.temperature_range == balcal::TemperatureRange::inside ? 1 : 0;
      sum += a.inclination_deg;
    }
    no_malloc_probe::phase = "temperature table, polynomial fit";
    if (table.use_polynomial(2) == balcal::TemperatureFitStatus::ok) {
      for (int k = 0; k < 36; ++k) {
        const S tc = S(10) + S(5) * static_cast<S>(k);
        const Vector3<S> m =
            sensor.at(static_cast<double>(tc)).reading_deg<S>(S(1), S(10) * static_cast<S>(k));
        solved_polynomial += balcal::solve(table, m, tc).toolface_valid() ? 1 : 0;
      }
    }
  }
  INFO(no_malloc_probe::report());
  CHECK(no_malloc_probe::eigen_failures == 0);
  CHECK(no_malloc_probe::new_calls == 0);
  CHECK(added == 6);
  CHECK(solved == 36);
  CHECK(solved_polynomial == 36);
  CHECK(inside == 26);  // 25…150 °C
  CHECK(std::isfinite(sum));
}
