// The batch solver (include/balcal/batch.hpp) against the scalar path: double within 1e-12° and
// equal statuses over a grid of attitudes, magnitudes and special inputs; the float toolface
// error bound; SoA == AoS; any thread count bit-identical; corrections (mean, LS, sector) as
// Correction::apply; no heap; the atan2 polynomial's error over a dense sweep.
//
// This file is also built by bench/CMakeLists.txt with other flags (scalar fallback, AVX2+FMA,
// AVX-512), so every instruction set the benchmarks dispatch to passes the same checks.

#define EIGEN_RUNTIME_NO_MALLOC 1

#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <numbers>
#include <random>
#include <vector>

#include "balcal/balcal.hpp"
#include "balcal/batch.hpp"

// ---- heap accounting: every operator new of the program is counted --------------------------
// Not under AddressSanitizer, which has its own operators (there the EIGEN_RUNTIME_NO_MALLOC
// check below still runs). GCC pairs the replaced operators with the inlined free() and warns;
// they do match.
#if defined(__SANITIZE_ADDRESS__)
#define BALCAL_TEST_COUNT_NEW 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define BALCAL_TEST_COUNT_NEW 0
#endif
#endif
#ifndef BALCAL_TEST_COUNT_NEW
#define BALCAL_TEST_COUNT_NEW 1
#endif

namespace {
std::atomic<std::size_t> g_allocations{0};
}  // namespace

#if BALCAL_TEST_COUNT_NEW
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#endif

using balcal::AttitudeColumns;
using balcal::AttitudeDeg;
using balcal::AttitudeStatus;
using balcal::BatchCounts;
using balcal::Correction;
using balcal::Matrix3;
using balcal::ParallelOptions;
using balcal::Vector3;
using balcal::VectorColumns;

namespace {

/// Inputs in both layouts and outputs, sized once.
template <class S>
struct Samples {
  std::vector<S> x, y, z;
  std::vector<Vector3<S>> aos;
  void push(const Vector3<S>& v) {
    x.push_back(v.x());
    y.push_back(v.y());
    z.push_back(v.z());
    aos.push_back(v);
  }
  [[nodiscard]] std::size_t size() const { return x.size(); }
  [[nodiscard]] VectorColumns<S> soa() const { return {x, y, z}; }
};

template <class S>
struct Outputs {
  std::vector<S> inc, tf;
  std::vector<AttitudeStatus> st;
  explicit Outputs(std::size_t n)
      : inc(n, S(-7)), tf(n, S(-7)), st(n, static_cast<AttitudeStatus>(99)) {}
  [[nodiscard]] AttitudeColumns<S> cols() { return {inc, tf, st}; }
};

/// Attitude grid of the brief: I = 0, tiny, 90°, 179.99°, ...; T across 0/360; several
/// magnitudes (g, volts at 5 V/g, counts, tiny).
template <class S>
Samples<S> attitude_grid() {
  Samples<S> s;
  const double incs[] = {0,     1e-12, 1e-9,  1e-7,  1e-5,  1e-3, 0.01,   0.1,      0.612,
                         1,     1.206, 1.998, 3.006, 5.004, 10,   30,     45,       60,
                         89.99, 90,    90.01, 120,   150,   179,  179.99, 179.9999, 180};
  std::vector<double> tfs;
  for (int k = 0; k <= 720; ++k) tfs.push_back(0.5 * k + 0.013 * (k % 7));
  for (double t : {1e-12, 1e-9, 1e-6, 359.999999, 360 - 1e-9, 360 - 1e-12, -1e-12, 89.9999999, 90.0,
                   180.0, 180 + 1e-12, 270.0, 45.0, 135.0, 225.0, 315.0}) {
    tfs.push_back(t);
  }
  const double mags[] = {1.0, 5.0, 32768.0, 1e-3};
  for (double m : mags) {
    for (double i : incs) {
      for (double t : tfs) {
        const Vector3<double> g = balcal::gravity_vector_deg(i, t) * m;
        s.push(g.cast<S>());
      }
    }
  }
  return s;
}

/// Special inputs: non-finite components, zero, subnormal, huge, near the toolface threshold.
template <class S>
Samples<S> special_inputs() {
  Samples<S> s;
  constexpr S nan = std::numeric_limits<S>::quiet_NaN();
  constexpr S inf = std::numeric_limits<S>::infinity();
  constexpr S den = std::numeric_limits<S>::denorm_min();
  constexpr S big = std::numeric_limits<S>::max();
  constexpr S tiny = std::numeric_limits<S>::min();
  const S thr = balcal::toolface_threshold<S>();
  const S vals[] = {S(0),
                    S(-0.0),
                    S(1),
                    S(-1),
                    S(0.5),
                    nan,
                    inf,
                    -inf,
                    den,
                    -den,
                    big,
                    -big,
                    tiny,
                    thr,
                    thr * S(0.999),
                    thr * S(1.001),
                    thr * S(1.5),
                    thr * S(2),
                    thr * S(2.01),
                    S(1e-20),
                    S(1e20)};
  for (S a : vals) {
    for (S b : vals) {
      for (S c : {S(0), S(1), S(-1), nan, inf, big, den, S(1e-30), S(-0.0)}) s.push({a, b, c});
    }
  }
  // Just around the threshold, on a ray at 37° toolface.
  for (int k = -40; k <= 40; ++k) {
    const S h = thr * (S(1) + S(k) / S(20));
    s.push({h * S(0.7986355), h * S(0.6018150), S(1)});
    s.push({h * S(0.7986355), h * S(0.6018150), S(-1)});
  }
  return s;
}

template <class S>
S tf_diff(S a, S b) {
  return std::abs(balcal::wrap_deg_180(a - b));
}

/// Compares batch outputs with the scalar solve of `ref[i]`; tol_deg(i) the allowed difference.
template <class S, class Ref, class Tol>
void require_matches_scalar(const Samples<S>& in, Outputs<S>& out, Ref&& ref, Tol&& tol_deg,
                            S* worst = nullptr) {
  std::size_t bad = 0;
  S max_diff = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const AttitudeDeg<S> a = ref(i);
    bool good = out.st[i] == a.status;
    if (a.status == AttitudeStatus::non_finite_input) {
      good = good && std::isnan(out.inc[i]) && std::isnan(out.tf[i]);
    } else {
      const S di = std::abs(out.inc[i] - a.inclination_deg);
      const S dt = a.status == AttitudeStatus::ok ? tf_diff(out.tf[i], a.toolface_deg)
                                                  : std::abs(out.tf[i] - a.toolface_deg);
      max_diff = std::max({max_diff, di, dt});
      good =
          good && di <= tol_deg(i) && dt <= tol_deg(i) && out.tf[i] >= S(0) && out.tf[i] < S(360);
    }
    if (!good && bad++ < 10) {
      UNSCOPED_INFO("sample " << i << " (" << in.x[i] << ", " << in.y[i] << ", " << in.z[i]
                              << "): batch I=" << out.inc[i] << " T=" << out.tf[i] << " status "
                              << balcal::to_string(out.st[i]) << "; scalar I=" << a.inclination_deg
                              << " T=" << a.toolface_deg << " status "
                              << balcal::to_string(a.status));
    }
  }
  if (worst != nullptr) *worst = max_diff;
  CHECK(bad == 0);
}

BatchCounts counts_of(const std::vector<AttitudeStatus>& st) {
  BatchCounts c;
  for (AttitudeStatus s : st) c.add(s);
  return c;
}

/// A sensor with bias, scale, misalignment and a small nonlinearity (so the group matrices of
/// a design differ and a wrong sector would show), in volts at 5 V/g.
template <class S>
Vector3<S> raw_reading(const Vector3<double>& g) {
  Matrix3<double> k;
  k << 5.01, 0.012, -0.008, -0.006, 4.98, 0.015, 0.004, -0.011, 5.02;
  const Vector3<double> b(0.021, -0.017, 0.009);
  Vector3<double> m = k * g + b;
  m.x() += 0.003 * g.x() * g.x();
  m.y() += -0.002 * g.y() * g.x();
  return m.cast<S>();
}

template <class S>
Correction<S> make_correction(const balcal::Design<S>& d) {
  std::vector<Vector3<S>> readings;
  for (int i = 0; i < d.position_count; ++i) {
    const auto& p = d.positions[static_cast<std::size_t>(i)];
    readings.push_back(
        raw_reading<S>(balcal::gravity_vector_deg<double>(p.inclination_deg, p.toolface_deg)));
  }
  const auto r = balcal::calibrate<S>(d, std::span<const Vector3<S>>(readings));
  REQUIRE(r.ok());
  return *r.correction;
}

}  // namespace

TEST_CASE("batch: instruction set of this build", "[batch]") {
  std::printf("batch kernels: %s, %zu doubles / %zu floats per vector\n", balcal::batch_isa(),
              balcal::batch_simd_width<double>(), balcal::batch_simd_width<float>());
  CHECK(balcal::batch_simd_width<float>() >= balcal::batch_simd_width<double>());
}

TEST_CASE("batch: double equals solve_attitude_deg within 1e-12 deg, same statuses", "[batch]") {
  const Samples<double> in = attitude_grid<double>();
  Outputs<double> out(in.size());
  const BatchCounts c = balcal::solve_attitudes_deg(in.soa(), out.cols());
  double worst = 0;
  require_matches_scalar(
      in, out, [&](std::size_t i) { return balcal::solve_attitude_deg(in.aos[i]); },
      [](std::size_t) { return 1e-12; }, &worst);
  std::printf("double grid: %zu samples, worst |dI|,|dT| vs scalar %.3g deg\n", in.size(), worst);
  CHECK(c == counts_of(out.st));
  CHECK(c.total() == in.size());
  CHECK(c.toolface_undefined > 0);  // I = 0 and I = 180 are in the grid
}

TEST_CASE("batch: special inputs take the scalar path's statuses and values", "[batch]") {
  const auto run = [](auto tag) {
    using S = decltype(tag);
    const Samples<S> in = special_inputs<S>();
    Outputs<S> out(in.size());
    const BatchCounts c = balcal::solve_attitudes_deg(in.soa(), out.cols());
    // Values of the special lanes come from the scalar path itself; regular lanes are within
    // the polynomial's error of it.
    const S tol = std::is_same_v<S, double> ? S(1e-12) : S(1e-4);
    require_matches_scalar(
        in, out, [&](std::size_t i) { return balcal::solve_attitude_deg(in.aos[i]); },
        [tol](std::size_t) { return tol; });
    CHECK(c == counts_of(out.st));
    CHECK(c.non_finite_input > 0);
    CHECK(c.zero_vector > 0);
    CHECK(c.toolface_undefined > 0);
    CHECK(c.ok > 0);
  };
  run(double{});
  run(float{});
}

TEST_CASE("batch: float toolface error within the documented inclination bound", "[batch]") {
  // Truth: the float correction's matrix and the float reading, multiplied and solved in double.
  // Float: C·M rounded in float (what makes float unfit near vertical), then the float solve.
  const Correction<float> cf = make_correction<float>(balcal::eabc_mean_design<float>(1.0f));
  const Matrix3<double> c_exact = cf.matrix().cast<double>();
  Samples<float> in;
  std::vector<AttitudeDeg<double>> truth;
  std::vector<double> inc_ref;
  const double incs[] = {0.01, 0.03, 0.1, 0.3, 0.612, 1, 2, 3, 5, 10, 30, 60, 90, 120, 170, 179.9};
  for (double i : incs) {
    for (int k = 0; k < 720; ++k) {
      const double t = 0.5 * k + 0.1;
      const Vector3<float> m = raw_reading<float>(balcal::gravity_vector_deg(i, t));
      in.push(m);
      truth.push_back(balcal::solve_attitude_deg<double>(c_exact * m.cast<double>()));
      inc_ref.push_back(i);
    }
  }
  Outputs<float> out(in.size());
  (void)balcal::solve_attitudes_deg(cf, in.soa(), out.cols());
  // Documented bound (docs/batch.md): |dT| ≤ 1e-4° + 4u·(Σₖ|c_xk·m_k| + Σₖ|c_yk·m_k|)/hypot(gx, gy)
  // rad, u = 2⁻²⁴: a few ulps of 360 plus the rounding of the horizontal components of C·M in
  // float. When the terms are at most |G| (small misalignment) that is ≤ 1e-4° + 9e-4°/I(deg).
  // |dI| ≤ 1e-4° (about 6 ulps of 180).
  constexpr double u = 0x1p-24;
  double worst_ratio = 0;  // max over samples of (|dT| − 1e-4°) / rounding term
  double worst_di = 0;
  double worst_dt = 0;
  std::size_t bad = 0;
  for (std::size_t j = 0; j < in.size(); ++j) {
    REQUIRE(out.st[j] == AttitudeStatus::ok);
    const Vector3<double> m = in.aos[j].cast<double>();
    const Vector3<double> g = c_exact * m;
    const double terms =
        (c_exact.row(0).cwiseAbs() * m.cwiseAbs() + c_exact.row(1).cwiseAbs() * m.cwiseAbs())(0);
    const double rounding_deg = 4 * u * terms / std::hypot(g.x(), g.y()) * 180 / std::numbers::pi;
    const double dt = std::abs(balcal::wrap_deg_180(double(out.tf[j]) - truth[j].toolface_deg));
    const double di = std::abs(double(out.inc[j]) - truth[j].inclination_deg);
    worst_ratio = std::max(worst_ratio, (dt - 1e-4) / rounding_deg);
    worst_di = std::max(worst_di, di);
    worst_dt = std::max(worst_dt, dt);
    if (dt > 1e-4 + rounding_deg || di > 1e-4) ++bad;
    if (std::getenv("BALCAL_TEST_VERBOSE") && j % 720 == 719) {
      std::printf("  I=%g: max |dT| %.3g deg (rounding term %.3g deg), max |dI| so far %.3g\n",
                  inc_ref[j], worst_dt, rounding_deg, worst_di);
      worst_dt = 0;
    }
  }
  std::printf("float: max |dI| %.3g deg; max (|dT| - 1e-4 deg)/rounding term %.3g (bound 1)\n",
              worst_di, worst_ratio);
  CHECK(bad == 0);
}

TEST_CASE("batch: SoA equals AoS, bit for bit", "[batch]") {
  const auto run = [](auto tag) {
    using S = decltype(tag);
    Samples<S> in = attitude_grid<S>();
    const Samples<S> sp = special_inputs<S>();
    for (std::size_t i = 0; i < sp.size(); ++i) in.push(sp.aos[i]);
    Outputs<S> a(in.size());
    Outputs<S> b(in.size());
    const BatchCounts ca = balcal::solve_attitudes_deg(in.soa(), a.cols());
    const BatchCounts cb =
        balcal::solve_attitudes_deg<S>(std::span<const Vector3<S>>(in.aos), b.cols());
    CHECK(ca == cb);
    std::size_t diff = 0;
    for (std::size_t i = 0; i < in.size(); ++i) {
      const bool same_i = a.inc[i] == b.inc[i] || (std::isnan(a.inc[i]) && std::isnan(b.inc[i]));
      const bool same_t = a.tf[i] == b.tf[i] || (std::isnan(a.tf[i]) && std::isnan(b.tf[i]));
      if (!same_i || !same_t || a.st[i] != b.st[i]) ++diff;
    }
    CHECK(diff == 0);
  };
  run(double{});
  run(float{});
}

TEST_CASE("batch: 1, 2 and 3 threads give bit-identical results", "[batch]") {
  const auto run = [](auto tag) {
    using S = decltype(tag);
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Samples<S> in;
    const std::size_t n = 100003;  // not a multiple of any vector width
    for (std::size_t i = 0; i < n; ++i) {
      if (i % 997 == 0) {
        in.push({S(0), S(0), S(i % 2 ? 1 : 0)});  // toolface undefined, zero vector
      } else {
        in.push(Vector3<double>(u(rng), u(rng), u(rng)).cast<S>());
      }
    }
    const Correction<S> corr = make_correction<S>(balcal::eabc_design<S>(S(3)));
    for (int with_corr = 0; with_corr < 2; ++with_corr) {
      std::vector<Outputs<S>> outs;
      std::vector<BatchCounts> counts;
      for (unsigned t : {1u, 2u, 3u}) {
        ParallelOptions opt;
        opt.threads = t;
        opt.min_samples_per_thread = 1000;  // force the split
        outs.emplace_back(n);
        counts.push_back(
            with_corr
                ? balcal::solve_attitudes_deg_parallel(opt, corr, in.soa(), outs.back().cols())
                : balcal::solve_attitudes_deg_parallel(opt, in.soa(), outs.back().cols()));
      }
      // AoS, 3 threads, too.
      ParallelOptions opt;
      opt.threads = 3;
      opt.min_samples_per_thread = 1000;
      outs.emplace_back(n);
      const std::span<const Vector3<S>> aos(in.aos);
      counts.push_back(
          with_corr ? balcal::solve_attitudes_deg_parallel<S>(opt, corr, aos, outs.back().cols())
                    : balcal::solve_attitudes_deg_parallel<S>(opt, aos, outs.back().cols()));
      for (std::size_t k = 1; k < outs.size(); ++k) {
        CHECK(counts[k] == counts[0]);
        CHECK(outs[k].inc == outs[0].inc);
        CHECK(outs[k].tf == outs[0].tf);
        CHECK(outs[k].st == outs[0].st);
      }
      CHECK(counts[0] == counts_of(outs[0].st));
    }
  };
  run(double{});
  run(float{});
}

TEST_CASE("batch: corrections (mean, LS, sector, blend) as Correction::apply", "[batch]") {
  // Tolerance: 1e-12° plus the rounding of G = C·M (FMA in the batch path, Eigen's product in the
  // scalar one), 8ε·|G|/hypot(gx, gy) rad. The group matrices differ by ~1e-3 here, so a sample
  // given the wrong sector would be off by far more.
  const double eps = std::numeric_limits<double>::epsilon();
  const double incs[] = {1e-9, 1e-4, 0.01, 0.612, 1, 3, 5.004, 45, 90, 135, 179.99};
  Samples<double> in;
  for (double i : incs) {
    for (int k = 0; k < 1440; ++k)
      in.push(raw_reading<double>(balcal::gravity_vector_deg(i, 0.25 * k)));
  }
  // Readings whose mean-matrix toolface sits on sector edges (within rounding): solve M = C⁻¹·g.
  const Correction<double> sector = make_correction<double>(balcal::eabc_design<double>(1.0));
  const Matrix3<double> inv = sector.matrix().inverse();
  for (double i : {0.5, 1.0, 3.0}) {
    for (double t : {0.0, 90.0, 180.0, 270.0, 360.0 - 1e-13, 1e-13, 90 + 1e-11, 270 - 1e-11}) {
      in.push(inv * balcal::gravity_vector_deg(i, t));
    }
  }
  in.push({0.0, 0.0, 0.0});
  in.push({std::nan(""), 1.0, 1.0});
  const Vector3<double> axis = inv * Vector3<double>(0, 0, 1);  // along the tool axis
  in.push(axis);

  struct Case {
    const char* name;
    Correction<double> c;
  };
  const Case cases[] = {
      {"TC", make_correction<double>(balcal::tc_design<double>())},
      {"EABC-mean", make_correction<double>(balcal::eabc_mean_design<double>(1.0))},
      {"LS", make_correction<double>(balcal::ls_design<double>(1.0))},
      {"EABC", sector},
      {"24-sector", make_correction<double>(balcal::equiangular_design<double>(
                        2.0, 72, 0.5, 3, balcal::CombineRule::sector))},
      {"EABC-blend", make_correction<double>(balcal::eabc_blend_design<double>(1.0))},
      // Sectors from −15°: the blend on the scalar path.
      {"blend from -15 deg", make_correction<double>(balcal::equiangular_design<double>(
                                 1.0, 12, 0.0, 3, balcal::CombineRule::blend))},
  };
  for (const Case& cs : cases) {
    INFO(cs.name);
    Outputs<double> out(in.size());
    const BatchCounts c = balcal::solve_attitudes_deg(cs.c, in.soa(), out.cols());
    require_matches_scalar(
        in, out, [&](std::size_t i) { return balcal::solve_attitude_deg(cs.c.apply(in.aos[i])); },
        [&](std::size_t i) {
          const Vector3<double> g = cs.c.apply(in.aos[i]);
          const double h = std::hypot(g.x(), g.y());
          return 1e-12 + (h > 0 ? 8 * eps * g.norm() / h * 180 / std::numbers::pi : 0.0);
        });
    CHECK(c == counts_of(out.st));
    // Sector choice: a wrong one moves the toolface by ≥ 1e-3°, far above the tolerance at the
    // inclinations ≥ 0.01° checked here (the rounding term there is < 1e-10°).
  }
  // Float, the sector and blend rules: statuses equal.
  Samples<float> inf;
  for (std::size_t i = 0; i < in.size(); ++i) inf.push(in.aos[i].cast<float>());
  for (const auto& d : {balcal::eabc_design<float>(1.0f), balcal::eabc_blend_design<float>(1.0f)}) {
    INFO(d.name);
    const Correction<float> sf = make_correction<float>(d);
    Outputs<float> outf(inf.size());
    (void)balcal::solve_attitudes_deg(sf, inf.soa(), outf.cols());
    std::size_t status_diff = 0;
    for (std::size_t i = 0; i < inf.size(); ++i) {
      if (outf.st[i] != balcal::solve_attitude_deg(sf.apply(inf.aos[i])).status) ++status_diff;
    }
    CHECK(status_diff == 0);
  }
}

TEST_CASE("batch: no heap allocation in the single-threaded solves", "[batch]") {
  const Samples<double> in = attitude_grid<double>();
  Outputs<double> out(in.size());
  Samples<float> inf;
  for (std::size_t i = 0; i < 5000; ++i) inf.push(in.aos[i].cast<float>());
  Outputs<float> outf(inf.size());
  const Correction<double> cd = make_correction<double>(balcal::eabc_design<double>(1.0));
  const Correction<float> cf = make_correction<float>(balcal::eabc_design<float>(1.0f));
  const Correction<double> bd = make_correction<double>(balcal::eabc_blend_design<double>(1.0));
  const Correction<float> bf = make_correction<float>(balcal::eabc_blend_design<float>(1.0f));
  const std::span<const Vector3<double>> aos(in.aos);
  const std::span<const Vector3<float>> aosf(inf.aos);
  const std::size_t before = g_allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  BatchCounts c;
  c += balcal::solve_attitudes_deg(in.soa(), out.cols());
  c += balcal::solve_attitudes_deg<double>(aos, out.cols());
  c += balcal::solve_attitudes_deg(cd, in.soa(), out.cols());
  c += balcal::solve_attitudes_deg<double>(cd, aos, out.cols());
  c += balcal::solve_attitudes_deg(cf, inf.soa(), outf.cols());
  c += balcal::solve_attitudes_deg<float>(cf, aosf, outf.cols());
  c += balcal::solve_attitudes_deg(bd, in.soa(), out.cols());
  c += balcal::solve_attitudes_deg(bf, inf.soa(), outf.cols());
  // Parallel front end on one thread (and below its split size) starts no thread.
  c += balcal::solve_attitudes_deg_parallel(ParallelOptions{2, 1u << 30}, in.soa(), out.cols());
  Eigen::internal::set_is_malloc_allowed(true);
  const std::size_t after = g_allocations.load();
  CHECK(after == before);
  CHECK(c.total() == 6 * in.size() + 3 * inf.size());
}

TEST_CASE("batch: optional outputs", "[batch]") {
  const Samples<double> in = attitude_grid<double>();
  Outputs<double> full(in.size());
  const BatchCounts cf = balcal::solve_attitudes_deg(in.soa(), full.cols());
  std::vector<double> tf_only(in.size());
  const BatchCounts ct =
      balcal::solve_attitudes_deg(in.soa(), AttitudeColumns<double>{{}, tf_only, {}});
  CHECK(ct == cf);
  CHECK(tf_only == full.tf);
  const BatchCounts none = balcal::solve_attitudes_deg(in.soa(), AttitudeColumns<double>{});
  CHECK(none == cf);
  // Empty input.
  CHECK(balcal::solve_attitudes_deg(VectorColumns<double>{}, AttitudeColumns<double>{}).total() ==
        0);
}

TEST_CASE("batch: Eigen N×3 columns", "[batch]") {
  Eigen::Matrix<double, Eigen::Dynamic, 3> m(37, 3);
  for (int i = 0; i < m.rows(); ++i)
    m.row(i) = balcal::gravity_vector_deg(3.0 * i, 10.0 * i).transpose();
  Outputs<double> out(37);
  const BatchCounts c = balcal::solve_attitudes_deg(balcal::columns_of(m), out.cols());
  CHECK(c.total() == 37);
  for (int i = 0; i < m.rows(); ++i) {
    const auto a = balcal::solve_attitude_deg<double>(m.row(i).transpose());
    CHECK(out.st[static_cast<std::size_t>(i)] == a.status);
    CHECK(std::abs(out.inc[static_cast<std::size_t>(i)] - a.inclination_deg) <= 1e-12);
  }
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3>> map(m.data(), m.rows(), 3);
  Outputs<double> out2(37);
  (void)balcal::solve_attitudes_deg(balcal::columns_of(map), out2.cols());
  CHECK(out2.inc == out.inc);
  CHECK(out2.tf == out.tf);
}

TEST_CASE("batch: atan2 polynomial error over a dense sweep", "[batch][heavy]") {
  // atan on [0, 1] against long double, 2·10⁶ points plus the ends; atan2 over a dense ring of
  // directions against std::atan2 (correctly rounded to within an ulp in glibc).
  const auto sweep = [](auto tag, double& max_rel01, double& max_abs2) {
    using S = decltype(tag);
    max_rel01 = 0;
    const int n = 2000000;
    for (int k = 0; k <= n; ++k) {
      const S t = static_cast<S>(static_cast<double>(k) / n);
      const long double ref = std::atan(static_cast<long double>(t));
      const long double got = balcal::batch_atan01(t);
      if (ref != 0) max_rel01 = std::max(max_rel01, double(std::fabs((got - ref) / ref)));
    }
    for (S t : {S(1e-30), S(1e-10), std::numeric_limits<S>::min(), S(1e-4), S(0.1), S(0.99999)}) {
      const long double ref = std::atan(static_cast<long double>(t));
      max_rel01 = std::max(max_rel01, double(std::fabs((balcal::batch_atan01(t) - ref) / ref)));
    }
    max_abs2 = 0;
    for (int k = 0; k < n; ++k) {
      const double a = -std::numbers::pi + 2 * std::numbers::pi * (k + 0.37) / n;
      const S x = static_cast<S>(std::cos(a));
      const S y = static_cast<S>(std::sin(a));
      const long double ref = std::atan2(static_cast<long double>(y), static_cast<long double>(x));
      max_abs2 = std::max(max_abs2, double(std::fabs(balcal::batch_atan2(y, x) - ref)));
    }
  };
  double rel_d, abs_d, rel_f, abs_f;
  sweep(double{}, rel_d, abs_d);
  sweep(float{}, rel_f, abs_f);
  std::printf("atan01 max relative error: double %.3g (%.2f ulp), float %.3g (%.2f ulp)\n", rel_d,
              rel_d / std::numeric_limits<double>::epsilon(), rel_f,
              rel_f / std::numeric_limits<float>::epsilon());
  std::printf("atan2 max absolute error: double %.3g rad = %.3g deg, float %.3g rad = %.3g deg\n",
              abs_d, abs_d * 180 / std::numbers::pi, abs_f, abs_f * 180 / std::numbers::pi);
  CHECK(rel_d < 8 * std::numeric_limits<double>::epsilon());
  CHECK(abs_d * 180 / std::numbers::pi < 1e-13);
  CHECK(rel_f < 8 * std::numeric_limits<float>::epsilon());
  CHECK(abs_f < 4 * std::numeric_limits<float>::epsilon() * std::numbers::pi);
}

TEST_CASE("batch: the kernel's angles in degrees over dense sweeps", "[batch][heavy]") {
  // Toolface over a ring of 2·10⁶ directions (gz = 0.3) and inclination over 10⁶ tilts from 0 to
  // 180°, against long double atan2 of the same (rounded) vector, degrees.
  const auto sweep = [](auto tag, double& max_t, double& max_i) {
    using S = decltype(tag);
    const std::size_t n = 2000000;
    std::vector<S> x(n), y(n), z(n, S(0.3)), inc(n), tf(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double a =
          2 * std::numbers::pi * (static_cast<double>(k) + 0.37) / static_cast<double>(n);
      x[k] = static_cast<S>(std::cos(a));
      y[k] = static_cast<S>(std::sin(a));
    }
    (void)balcal::solve_attitudes_deg(VectorColumns<S>{x, y, z}, AttitudeColumns<S>{inc, tf, {}});
    const long double r2d = 180.0L / 3.141592653589793238462643383279502884L;
    max_t = 0;
    for (std::size_t k = 0; k < n; ++k) {
      long double ref =
          std::atan2(static_cast<long double>(y[k]), static_cast<long double>(x[k])) * r2d;
      if (ref < 0) ref += 360;
      long double d = std::fabs(static_cast<long double>(tf[k]) - ref);
      d = std::min(d, 360 - d);
      max_t = std::max(max_t, static_cast<double>(d));
    }
    for (std::size_t k = 0; k < n; ++k) {
      const double a = std::numbers::pi * static_cast<double>(k) / static_cast<double>(n - 1);
      x[k] = static_cast<S>(std::sin(a) * 0.6);
      y[k] = static_cast<S>(std::sin(a) * 0.8);
      z[k] = static_cast<S>(std::cos(a));
    }
    (void)balcal::solve_attitudes_deg(VectorColumns<S>{x, y, z}, AttitudeColumns<S>{inc, tf, {}});
    max_i = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const long double h =
          std::hypot(static_cast<long double>(x[k]), static_cast<long double>(y[k]));
      const long double ref = std::atan2(h, static_cast<long double>(z[k])) * r2d;
      max_i =
          std::max(max_i, static_cast<double>(std::fabs(static_cast<long double>(inc[k]) - ref)));
    }
  };
  double td, id, tf, i_f;
  sweep(double{}, td, id);
  sweep(float{}, tf, i_f);
  std::printf("kernel, degrees: double max |dT| %.3g, |dI| %.3g; float max |dT| %.3g, |dI| %.3g\n",
              td, id, tf, i_f);
  CHECK(td < 1e-12);
  CHECK(id < 1e-12);
  CHECK(tf < 4 * 3.05e-5);   // 4 ulps of 360 in float
  CHECK(i_f < 4 * 1.53e-5);  // 4 ulps of 180
}

TEST_CASE("batch: streaming stores of large batches change nothing", "[batch]") {
  // Above BALCAL_BATCH_STREAM_MIN_SAMPLES the outputs are written with streaming stores after an
  // alignment peel, on the sets whose vector is a whole cache line (AVX-512); compare with the same
  // samples solved in small (never streamed) pieces, with output arrays misaligned by 0..3
  // elements, I and T misaligned differently.
  const std::size_t n = std::size_t(BALCAL_BATCH_STREAM_MIN_SAMPLES) + 1237;
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Samples<double> in;
  for (std::size_t i = 0; i < n; ++i) in.push({u(rng), u(rng), i % 5001 == 0 ? 0.0 : u(rng)});
  const Correction<double> corr = make_correction<double>(balcal::eabc_mean_design<double>(2.0));
  Outputs<double> ref(n);
  for (std::size_t b = 0; b < n; b += 1000) {
    const std::size_t e = std::min(n, b + 1000);
    (void)balcal::solve_attitudes_deg(corr, in.soa().subrange(b, e), ref.cols().subrange(b, e));
  }
  for (std::size_t off_i : {0u, 1u, 3u}) {
    for (std::size_t off_t : {0u, 2u}) {
      std::vector<double> bi(n + 8, -1), bt(n + 8, -1);
      std::vector<AttitudeStatus> st(n);
      const AttitudeColumns<double> out{{bi.data() + off_i, n}, {bt.data() + off_t, n}, st};
      const BatchCounts c = balcal::solve_attitudes_deg(corr, in.soa(), out);
      CHECK(c == counts_of(ref.st));
      CHECK(std::equal(ref.inc.begin(), ref.inc.end(),
                       bi.begin() + static_cast<std::ptrdiff_t>(off_i)));
      CHECK(std::equal(ref.tf.begin(), ref.tf.end(),
                       bt.begin() + static_cast<std::ptrdiff_t>(off_t)));
      CHECK(st == ref.st);
      // AoS too.
      std::fill(bi.begin(), bi.end(), -1.0);
      (void)balcal::solve_attitudes_deg<double>(corr, std::span<const Vector3<double>>(in.aos),
                                                out);
      CHECK(std::equal(ref.inc.begin(), ref.inc.end(),
                       bi.begin() + static_cast<std::ptrdiff_t>(off_i)));
    }
  }
}
