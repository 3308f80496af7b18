// The header-only core compiled with -fno-exceptions (and Catch2's
// CATCH_CONFIG_DISABLE_EXCEPTIONS), with Eigen's heap switched off around every core call, in
// float and double (issue 6).
// Built only by the noexcept targets of tests/CMakeLists.txt, which also build the other core
// tests this way.
//
// EIGEN_RUNTIME_NO_MALLOC's check is an eigen_assert, which NDEBUG (Release) compiles out, so
// eigen_assert is routed to a recorder that works in every build type; the global operator new
// is replaced by a counting one as well, to catch allocations outside Eigen.

#if defined(__cpp_exceptions) || defined(__EXCEPTIONS)
#error "this test must be compiled with -fno-exceptions"
#endif

#define EIGEN_RUNTIME_NO_MALLOC

namespace noexcept_probe {
void record_eigen_assert(const char* expression, const char* file, int line) noexcept;
}  // namespace noexcept_probe

#define eigen_assert(x) \
  ((x) ? static_cast<void>(0) : ::noexcept_probe::record_eigen_assert(#x, __FILE__, __LINE__))

#include <array>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <new>
#include <span>

#include <catch2/catch.hpp>

#include "balcal/balcal.hpp"

namespace noexcept_probe {

int eigen_failures = 0;
const char* first_expression = "";
const char* first_file = "";
int first_line = 0;
bool counting = false;
int new_calls = 0;

void record_eigen_assert(const char* expression, const char* file, int line) noexcept {
  if (eigen_failures++ == 0) {
    first_expression = expression;
    first_file = file;
    first_line = line;
  }
}

void* counted_malloc(std::size_t size) noexcept {
  if (counting) ++new_calls;
  // Without exceptions Eigen signals a failed allocation by asking for SIZE_MAX bytes.
  if (size > static_cast<std::size_t>(PTRDIFF_MAX)) std::abort();
  void* p = std::malloc(size == 0 ? 1 : size);
  if (p == nullptr) std::abort();  // no exceptions: out of memory ends the test
  return p;
}

/// Eigen's heap forbidden and operator new counted for its lifetime. No Catch2 macro inside.
class NoHeap {
 public:
  NoHeap() noexcept {
    eigen_failures = 0;
    new_calls = 0;
    Eigen::internal::set_is_malloc_allowed(false);
    counting = true;
  }
  ~NoHeap() {
    counting = false;
    Eigen::internal::set_is_malloc_allowed(true);
  }
  NoHeap(const NoHeap&) = delete;
  NoHeap& operator=(const NoHeap&) = delete;
};

}  // namespace noexcept_probe

void* operator new(std::size_t size) { return noexcept_probe::counted_malloc(size); }
void* operator new[](std::size_t size) { return noexcept_probe::counted_malloc(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return noexcept_probe::counted_malloc(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return noexcept_probe::counted_malloc(size);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace {

using balcal::Vector3;

template <class S>
struct Outcome {
  int calibrations = 0;
  int ok = 0;
  int applied = 0;
  int ok_attitudes = 0;
  int finite_stats = 0;
};

/// Readings of an affine sensor M = 5·(K·g + b) at a design's positions, fixed storage.
template <class S>
std::array<Vector3<S>, balcal::max_design_positions> readings_of(
    const balcal::Design<S>& d) noexcept {
  balcal::Matrix3<S> K;
  K << S(1.002), S(0.003), S(-0.001), S(-0.002), S(0.998), S(0.004), S(0.001), S(-0.003), S(1.001);
  const Vector3<S> b(S(0.001), S(-0.002), S(0.0015));
  std::array<Vector3<S>, balcal::max_design_positions> m{};
  for (int i = 0; i < d.position_count; ++i) {
    const auto& p = d.positions[static_cast<std::size_t>(i)];
    m[static_cast<std::size_t>(i)] =
        S(5) * (K * balcal::gravity_vector_deg(p.inclination_deg, p.toolface_deg) + b);
  }
  return m;
}

/// Every core entry point: the design factories, calibrate (each rule, failure paths included),
/// ReadingAverager, apply / sector_of / matrix_for, solve in degrees and radians, the gravity
/// vector, angle helpers and ErrorAccumulator. Nothing here may allocate.
template <class S>
void run_core(Outcome<S>& out) noexcept {
  const S ic = S(1.206);
  std::array<balcal::Position<S>, 8> spread{};
  for (int i = 0; i < 8; ++i) spread[static_cast<std::size_t>(i)] = {S(3.006), S(45) * S(i)};
  const std::array<balcal::Design<S>, 10> designs = {
      balcal::tc_design<S>(),
      balcal::bc_design(ic),
      balcal::abc_design(ic),
      balcal::eabc_mean_design(ic),
      balcal::eabc_design(ic),
      balcal::ls_design(ic),
      balcal::ls_design<S>(std::span<const balcal::Position<S>>(spread)),
      balcal::equiangular_design(S(5.004), 24, S(0.5), 3, balcal::CombineRule::sector),
      balcal::equiangular_design(S(5.004), 24, S(0.5), 24, balcal::CombineRule::least_squares),
      balcal::equiangular_design(S(5.004), 7, S(0), 3),  // invalid: rejected, not thrown
  };
  for (const balcal::Design<S>& d : designs) {
    const auto m = readings_of(d);
    const std::span<const Vector3<S>> readings(m.data(),
                                               static_cast<std::size_t>(d.position_count));
    const balcal::CalibrationResult<S> r = balcal::calibrate(d, readings);
    ++out.calibrations;
    if (!r.ok()) continue;
    ++out.ok;
    const balcal::Correction<S>& c = *r.correction;
    balcal::ErrorAccumulator<S> acc;
    for (int k = 0; k <= 72; ++k) {
      const S t = S(5) * S(k);
      const Vector3<S> raw = S(5) * balcal::gravity_vector_deg(ic, t);
      const Vector3<S> g = c.apply(raw);
      (void)c.sector_of(raw);
      (void)c.matrix_for(raw);
      ++out.applied;
      const balcal::AttitudeDeg<S> a = balcal::solve_attitude_deg<S>(g);
      if (a.toolface_valid()) ++out.ok_attitudes;
      (void)balcal::solve_attitude_rad<S>(g);
      acc.add(ic, t, a);
      (void)balcal::toolface_error_deg(a.toolface_deg, t);
      (void)balcal::wrap_deg_180(t - S(400));
      (void)balcal::sincos_deg(t);
    }
    const balcal::ErrorStats<S> s = acc.result();
    if (std::isfinite(s.toolface_error_deg.std_dev)) ++out.finite_stats;
  }

  // Failure paths: a mismatched count, a non-finite reading, strict limits, the averager with a
  // missing position and with every position.
  const balcal::Design<S> eabc = balcal::eabc_mean_design(ic);
  auto m = readings_of(eabc);
  (void)balcal::calibrate(eabc, std::span<const Vector3<S>>(m.data(), 5));
  balcal::CalibrationLimits<S> strict;
  strict.max_condition = S(2);
  (void)balcal::calibrate(eabc, std::span<const Vector3<S>>(m.data(), 12), strict);
  m[3].x() = std::numeric_limits<S>::quiet_NaN();
  (void)balcal::calibrate(eabc, std::span<const Vector3<S>>(m.data(), 12));
  (void)balcal::solve_attitude_deg<S>(m[3]);
  (void)balcal::solve_attitude_deg<S>(Vector3<S>::Zero());
  balcal::ReadingAverager<S> avg;
  const auto good = readings_of(eabc);
  for (int i = 0; i < 11; ++i) (void)avg.add(i, good[static_cast<std::size_t>(i)]);
  (void)avg.calibrate(eabc);
  (void)avg.add(11, good[11]);
  (void)avg.add(99, good[11]);  // out of range: ignored
  if (avg.calibrate(eabc).ok()) ++out.ok;
}

}  // namespace

TEST_CASE("noexcept build: exceptions are off", "[noexcept]") {
#if defined(__cpp_exceptions) || defined(__EXCEPTIONS)
  FAIL("compiled with exceptions");
#else
  SUCCEED("compiled with -fno-exceptions");
#endif
}

TEST_CASE("noexcept build: the probes see a heap allocation", "[noexcept][no_malloc]") {
  int failures = 0;
  int news = 0;
  {
    noexcept_probe::NoHeap scope;
    Eigen::MatrixXd heap(6, 6);  // dynamic: allocates
    heap.setZero();
    static void* volatile sink;
    sink = ::operator new(16);
    ::operator delete(sink);
    failures = noexcept_probe::eigen_failures;
    news = noexcept_probe::new_calls;
  }
  CHECK(failures >= 1);
  CHECK(news >= 1);
}

TEMPLATE_TEST_CASE("noexcept build: every core call runs without heap", "[noexcept][no_malloc]",
                   float, double) {
  using S = TestType;
  Outcome<S> out;
  int failures = 0;
  int news = 0;
  {
    noexcept_probe::NoHeap scope;
    run_core(out);
    failures = noexcept_probe::eigen_failures;
    news = noexcept_probe::new_calls;
  }
  INFO("first Eigen assertion: " << noexcept_probe::first_expression << " at "
                                 << noexcept_probe::first_file << ':'
                                 << noexcept_probe::first_line);
  CHECK(failures == 0);
  CHECK(news == 0);
  CHECK(out.calibrations == 10);
  CHECK(out.ok == 10);  // nine designs calibrate (the invalid one does not), plus the averager
  CHECK(out.applied == 9 * 73);
  CHECK(out.ok_attitudes == 9 * 73);
  CHECK(out.finite_stats == 9);
}
