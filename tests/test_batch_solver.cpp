// The app's run-time choice of the batch solver (src/isa/batch_solver.hpp): the sets this CPU runs,
// widest first; each set of the app library solves as the scalar path does (double within
// 1e-12° plus the rounding of C·M, equal statuses; float statuses equal); the parallel front end
// bit-identical to one thread; --isa in `balcal apply` and `balcal design`. The kernels
// themselves are tested per instruction set by test_batch_<isa> (bench/CMakeLists.txt).

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <numbers>
#include <set>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "balcal/balcal.hpp"
#include "core_test_support.hpp"
#include "isa/batch_solver.hpp"
#include "isa/cpu_features.hpp"

using balcal::AttitudeStatus;
using balcal::Correction;
using balcal::Vector3;
using balcal::app::available_batch_solvers;
using balcal::app::BatchSolver;
using balcal::app::find_batch_solver;

namespace {

std::vector<std::string_view> runnable_names() {
  std::vector<std::string_view> names;
  for (const BatchSolver* s : available_batch_solvers()) names.push_back(s->name);
  return names;
}

/// Readings of a 2 %-misaligned, biased sensor at 5 V/g over inclinations from 1e-9° to 179.99°
/// and every quarter degree of toolface, plus the special inputs.
template <class S>
std::vector<Vector3<S>> readings() {
  const balcal_test::AffineSensor sensor = balcal_test::random_affine_sensor(7, 5.0);
  std::vector<Vector3<S>> m;
  for (double i : {1e-9, 1e-4, 0.01, 0.612, 1.0, 3.0, 5.004, 45.0, 90.0, 135.0, 179.99}) {
    for (int k = 0; k < 1440; ++k)
      m.push_back(sensor.reading_deg<double>(i, 0.25 * k).template cast<S>());
  }
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  m.push_back({0, 0, 0});
  m.push_back({nan, 1, 1});
  m.push_back({1, inf, 1});
  return m;
}

/// The correction of design d from the sensor of readings() with a small square term on x, so
/// that the group matrices differ (by ~1e-3: a lane given the wrong sector is far off).
template <class S>
Correction<S> correction(const balcal::Design<S>& d) {
  const balcal_test::AffineSensor sensor = balcal_test::random_affine_sensor(7, 5.0);
  auto readings = balcal_test::readings_of(d, sensor);
  for (int i = 0; i < readings.count; ++i) {
    const Vector3<S> g =
        balcal::gravity_vector_deg<S>(d.positions[i].inclination_deg, d.positions[i].toolface_deg);
    readings.values[i].x() += S(0.015) * g.x() * g.x();
  }
  const auto r = balcal::calibrate<S>(d, readings.span());
  REQUIRE(r.ok());
  return *r.correction;
}

template <class S>
struct Solved {
  std::vector<S> inc, tf;
  std::vector<AttitudeStatus> st;
  explicit Solved(std::size_t n) : inc(n), tf(n), st(n) {}
  balcal::AttitudeColumns<S> cols() { return {inc, tf, st}; }
};

template <class S>
struct Columns {
  std::vector<S> x, y, z;
  explicit Columns(const std::vector<Vector3<S>>& m) {
    for (const Vector3<S>& v : m) {
      x.push_back(v.x());
      y.push_back(v.y());
      z.push_back(v.z());
    }
  }
  balcal::VectorColumns<S> cols() const { return {x, y, z}; }
};

/// The "flags" of /proc/cpuinfo's first processor (empty when there is none).
std::set<std::string> cpuinfo_flags() {
  std::ifstream in("/proc/cpuinfo");
  std::set<std::string> flags;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("flags", 0) != 0) continue;
    std::istringstream words(line.substr(line.find(':') + 1));
    for (std::string w; words >> w;) flags.insert(w);
    break;
  }
  return flags;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b));
}

}  // namespace

TEST_CASE("batch solver: the sets this CPU runs, widest first", "[batch_solver]") {
  const std::vector<std::string_view> names = runnable_names();
  REQUIRE(!names.empty());
  CHECK(names.back() == "scalar");
  CHECK(&balcal::app::widest_batch_solver() == available_batch_solvers().front());
  CHECK(find_batch_solver("auto") == available_batch_solvers().front());
  CHECK(find_batch_solver("avx") == nullptr);
  CHECK(find_batch_solver("") == nullptr);
  const std::span<const std::string_view> built = balcal::app::built_isa_sets;
  CHECK(built.back() == "scalar");
  std::vector<std::string_view> expected;
  for (std::string_view n : built) {
    if (balcal::app::cpu_runs_isa(n)) expected.push_back(n);
  }
  CHECK(names == expected);
  // Each set's CPU test (src/isa/cpu_features.hpp) against the kernel's own view of the CPU
  // (/proc/cpuinfo's flags, which also drop what the OS does not enable), where there is one: a
  // set runs exactly when every flag cmake/BalcalIsa.cmake lists for it (CPUINFO) is there, and
  // a set has a CPU test exactly when it lists flags.
  struct SetFlags {
    std::string_view name;
    const char* cpuinfo;
  };
#define BALCAL_ISA_FLAGS_(isa, cpuinfo) SetFlags{#isa, cpuinfo},
  constexpr SetFlags set_flags[] = {BALCAL_ISA_SETS_CPUINFO(BALCAL_ISA_FLAGS_)};
#undef BALCAL_ISA_FLAGS_
  REQUIRE(std::size(set_flags) == built.size());
  const std::set<std::string> flags = cpuinfo_flags();
  for (const SetFlags& set : set_flags) {
    CAPTURE(set.name, set.cpuinfo);
    std::istringstream want(set.cpuinfo);
    bool listed = false;
    bool has_all = true;
    for (std::string f; want >> f;) {
      listed = true;
      has_all = has_all && flags.count(f) != 0;
    }
    const bool tested =
        std::any_of(std::begin(balcal::app::isa_cpu_tests), std::end(balcal::app::isa_cpu_tests),
                    [&](const balcal::app::IsaCpuTest& t) { return t.name == set.name; });
    CHECK(tested == listed);
    if (!flags.empty()) CHECK(balcal::app::cpu_runs_isa(set.name) == has_all);
  }
#if defined(__x86_64__) && __has_include(<xsimd/xsimd.hpp>)
  // An x86-64 build with xsimd (which the bootstrap installs) carries every set: each one with a
  // CPU test (src/isa/cpu_features.hpp), then sse2 and scalar (cmake/BalcalIsa.cmake).
  CHECK(built.size() == std::size(balcal::app::isa_cpu_tests) + 2);
  for (const balcal::app::IsaCpuTest& t : balcal::app::isa_cpu_tests) {
    CAPTURE(t.name);
    CHECK(std::find(built.begin(), built.end(), t.name) != built.end());
  }
#endif
  std::size_t wider_lanes = 0;
  std::set<std::string_view> kernels;
  for (const BatchSolver* s : available_batch_solvers()) {
    CAPTURE(s->name, s->isa);
    CHECK(find_batch_solver(s->name) == s);
    // Each set's units were built with flags of their own (each generated unit checks at compile
    // time that they give the kernels cmake/BalcalIsa.cmake names for it).
    CHECK(kernels.insert(s->isa).second);
    // Widest first: no more lanes down the list, a float vector twice as wide as a double one.
    if (wider_lanes != 0) CHECK(s->width_double <= wider_lanes);
    wider_lanes = s->width_double;
    CHECK(s->width_float == (s->width_double == 1 ? 1 : 2 * s->width_double));
  }
  CHECK(wider_lanes == 1);
  CHECK(available_batch_solvers().back()->isa == std::string_view("scalar_nofma"));
}

TEST_CASE("batch solver: every set solves as the scalar path", "[batch_solver]") {
  const double eps = std::numeric_limits<double>::epsilon();
  const std::vector<Vector3<double>> base = readings<double>();
  struct Case {
    const char* name;
    Correction<double> c;
  };
  const Case cases[] = {
      {"EABC-mean", correction<double>(balcal::eabc_mean_design<double>(1.0))},
      {"LS", correction<double>(balcal::ls_design<double>(1.0))},
      {"EABC", correction<double>(balcal::eabc_design<double>(1.0))},
      {"EABC-blend", correction<double>(balcal::eabc_blend_design<double>(1.0))},
  };
  for (const BatchSolver* s : available_batch_solvers()) {
    for (const Case& cs : cases) {
      CAPTURE(s->name, cs.name);
      // The readings, plus readings whose mean-corrected u = matrix()·M lies on a quadrant edge
      // (within rounding, ±0 included): where the quadrant rules' lane lookups must defer to
      // the scalar path.
      std::vector<Vector3<double>> m = base;
      const balcal::Matrix3<double> inv = cs.c.matrix().inverse();
      for (int k = 1; k <= 40; ++k) {
        const double i = 0.25 * k;
        for (double edge : {0.0, 90.0, 180.0, 270.0}) {
          for (int j = -4; j <= 4; ++j)
            m.push_back(inv * balcal::gravity_vector_deg(i, edge + j * 1e-14));
        }
      }
      const Columns<double> soa(m);
      Solved<double> a(m.size()), b(m.size());
      const balcal::BatchCounts ca = s->solve(cs.c, soa.cols(), a.cols());
      const balcal::BatchCounts cb = s->solve(cs.c, std::span<const Vector3<double>>(m), b.cols());
      CHECK(ca == cb);
      std::size_t bad = 0;
      for (std::size_t i = 0; i < m.size(); ++i) {
        const Vector3<double> g = cs.c.apply(m[i]);
        const balcal::AttitudeDeg<double> r = balcal::solve_attitude_deg(g);
        // 1e-12° plus the rounding of G = C·M (FMA in the batch path): test_batch.cpp's bound.
        const double h = std::hypot(g.x(), g.y());
        const double tol = 1e-12 + (h > 0 ? 8 * eps * g.norm() / h * 180 / std::numbers::pi : 0.0);
        const bool ok =
            a.st[i] == r.status && b.st[i] == r.status && same_bits(a.inc[i], b.inc[i]) &&
            same_bits(a.tf[i], b.tf[i]) &&
            (std::isnan(r.inclination_deg) ? std::isnan(a.inc[i])
                                           : std::abs(a.inc[i] - r.inclination_deg) <= 1e-12) &&
            (r.status != AttitudeStatus::ok ||
             std::abs(balcal::wrap_deg_180(a.tf[i] - r.toolface_deg)) <= tol);
        if (!ok) ++bad;
      }
      CHECK(bad == 0);
    }
    // Float: the same statuses (the angles' bound is test_batch.cpp's).
    const std::vector<Vector3<float>> mf = readings<float>();
    for (const auto& d :
         {balcal::eabc_design<float>(1.0f), balcal::eabc_blend_design<float>(1.0f)}) {
      CAPTURE(s->name, d.name);
      const Correction<float> cf = correction<float>(d);
      Solved<float> f(mf.size());
      (void)s->solve(cf, Columns<float>(mf).cols(), f.cols());
      std::size_t status_diff = 0;
      for (std::size_t i = 0; i < mf.size(); ++i) {
        if (f.st[i] != balcal::solve_attitude_deg(cf.apply(mf[i])).status) ++status_diff;
      }
      CHECK(status_diff == 0);
    }
  }
}

TEST_CASE("batch solver: parallel solves are bit-identical to one thread", "[batch_solver]") {
  std::vector<Vector3<double>> m = readings<double>();
  while (m.size() < 50000) m.insert(m.end(), m.begin(), m.begin() + 4000);
  const Columns<double> soa(m);
  const Correction<double> c = correction<double>(balcal::eabc_mean_design<double>(1.0));
  for (const BatchSolver* s : available_batch_solvers()) {
    CAPTURE(s->name);
    Solved<double> one(m.size());
    const balcal::BatchCounts c1 = s->solve(c, soa.cols(), one.cols());
    for (unsigned threads : {2u, 3u, 7u}) {
      CAPTURE(threads);
      Solved<double> many(m.size());
      const balcal::BatchCounts cn = s->solve_parallel<double>(
          {.threads = threads, .min_samples_per_thread = 1000}, c, soa.cols(), many.cols());
      CHECK(cn == c1);
      CHECK(many.st == one.st);
      CHECK(std::memcmp(many.inc.data(), one.inc.data(), m.size() * sizeof(double)) == 0);
      CHECK(std::memcmp(many.tf.data(), one.tf.data(), m.size() * sizeof(double)) == 0);
    }
  }
}
