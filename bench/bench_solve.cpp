// bench_solve: throughput of the batch attitude solve, per sample "G = C·M, then
// I = atan2(hypot(gx, gy), gz), T = atan2(gy, gx)", against
//   plain_loop  — a loop over Eigen::Vector3 with std::atan2 and std::hypot (the baseline),
//   scalar_api  — a loop over balcal::solve_attitude_deg(C.apply(M)) (the scalar library path),
//   memcopy     — a kernel that only moves the same bytes (read 3 values, write 2): the limit;
//   memcopy_nt  — the same with streaming stores (balcal streams its outputs above 2¹⁸ samples).
// N = 10³, 10⁵, 10⁷; 1 and 2 threads; float and double; SoA and AoS. Counters: samples/s and
// bytes/s (bytes read + written per sample, status included where written).
// The batch kernels are the app's batch solver (src/isa/batch_solver.hpp) of the widest
// instruction set of the CPU, the memory-only kernels of the same set (memory_kernels.hpp); the
// isa/... rows compare every set the CPU has. bench/README.md has the table and how to run it.

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "balcal/balcal.hpp"
#include "balcal/batch.hpp"
#include "isa/batch_solver.hpp"
#include "memory_kernels.hpp"

namespace {

using balcal::AttitudeStatus;
using balcal::Correction;
using balcal::Matrix3;
using balcal::Vector3;
using balcal::app::BatchSolver;
using balcal_bench::MemoryKernels;

/// The kernels of one instruction set: the app's batch solver and the memory-only kernels.
struct Kernels {
  const BatchSolver* solver = nullptr;
  const MemoryKernels* memory = nullptr;
};

/// The set called `name`'s kernels (the widest for "auto"); {} when this CPU does not run it.
Kernels kernels_of(std::string_view name) {
  return {balcal::app::find_batch_solver(name), balcal_bench::memory_kernel_sets().find(name)};
}

/// The readings of a sensor with bias, scale and misalignment, in volts (5 V/g), at attitudes
/// spread over the sphere, and EABC's corrections calibrated at 3°: EABC-mean (the mean rule, the
/// baseline "balcal"), EABC (the sector rule) and EABC-blend.
template <class S>
struct Data {
  std::vector<S> x, y, z;
  std::vector<Vector3<S>> aos;
  std::vector<S> a, b;  // outputs (I, T)
  std::vector<AttitudeStatus> st;
  Correction<S> mean, sector, blend;

  static Matrix3<double> sensor() {
    Matrix3<double> k;
    k << 5.01, 0.012, -0.008, -0.006, 4.98, 0.015, 0.004, -0.011, 5.02;
    return k;
  }
  static Vector3<S> reading(const Vector3<double>& g) {
    return (sensor() * g + Vector3<double>(0.021, -0.017, 0.009)).cast<S>();
  }
  static Correction<S> calibrated(const balcal::Design<S>& d) {
    std::vector<Vector3<S>> r;
    for (int i = 0; i < d.position_count; ++i) {
      const auto& p = d.positions[static_cast<std::size_t>(i)];
      r.push_back(reading(balcal::gravity_vector_deg<double>(p.inclination_deg, p.toolface_deg)));
    }
    return *balcal::calibrate<S>(d, std::span<const Vector3<S>>(r)).correction;
  }

  Data()
      : mean(calibrated(balcal::eabc_mean_design<S>(S(3)))),
        sector(calibrated(balcal::eabc_design<S>(S(3)))),
        blend(calibrated(balcal::eabc_blend_design<S>(S(3)))) {}

  /// The instance, with at least n samples.
  static Data& get(std::size_t n) {
    static Data d;
    if (d.x.size() < n) {
      std::mt19937_64 rng(12345);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      d.x.resize(n);
      d.y.resize(n);
      d.z.resize(n);
      d.aos.resize(n);
      d.a.assign(n, S(0));
      d.b.assign(n, S(0));
      d.st.assign(n, AttitudeStatus::ok);
      for (std::size_t i = 0; i < n; ++i) {
        Vector3<double> g;
        do {
          g = Vector3<double>(u(rng), u(rng), u(rng));
        } while (g.squaredNorm() > 1.0 || g.squaredNorm() < 1e-6);
        const Vector3<S> m = reading(g.normalized());
        d.x[i] = m.x();
        d.y[i] = m.y();
        d.z[i] = m.z();
        d.aos[i] = m;
      }
    }
    return d;
  }
};

enum class Layout { soa, aos };
enum class Kind {
  balcal,
  balcal_status,
  balcal_sector,
  balcal_blend,
  balcal_raw,
  memcopy,
  memcopy_status,
  memcopy_nt,
  plain_loop,
  scalar_api
};

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::balcal: return "balcal";
    case Kind::balcal_status: return "balcal_status";
    case Kind::balcal_sector: return "balcal_sector";
    case Kind::balcal_blend: return "balcal_blend";
    case Kind::balcal_raw: return "balcal_nocorr";
    case Kind::memcopy: return "memcopy";
    case Kind::memcopy_status: return "memcopy_status";
    case Kind::memcopy_nt: return "memcopy_nt";
    case Kind::plain_loop: return "plain_loop";
    case Kind::scalar_api: return "scalar_api";
  }
  return "?";
}

bool writes_status(Kind k) { return k == Kind::balcal_status || k == Kind::memcopy_status; }

/// The baseline: Eigen::Vector3 and std::atan2, one sample at a time.
template <class S>
balcal::BatchCounts plain_loop(const Matrix3<S>& c, const Vector3<S>* m, S* inc, S* tf,
                               std::size_t n) {
  constexpr S r2d = S(180) / std::numbers::pi_v<S>;
  for (std::size_t i = 0; i < n; ++i) {
    const Vector3<S> g = c * m[i];
    inc[i] = std::atan2(std::hypot(g.x(), g.y()), g.z()) * r2d;
    S t = std::atan2(g.y(), g.x()) * r2d;
    if (t < S(0)) t += S(360);
    tf[i] = t;
  }
  return {n, 0, 0, 0};
}

/// The scalar library path, one sample at a time.
template <class S>
balcal::BatchCounts scalar_api(const Correction<S>& c, const Vector3<S>* m, S* inc, S* tf,
                               std::size_t n) {
  balcal::BatchCounts counts;
  for (std::size_t i = 0; i < n; ++i) {
    const balcal::AttitudeDeg<S> a = balcal::solve_attitude_deg<S>(c.apply(m[i]));
    inc[i] = a.inclination_deg;
    tf[i] = a.toolface_deg;
    counts.add(a.status);
  }
  return counts;
}

template <class S>
void run(benchmark::State& state, Kernels k, Kind kind, Layout layout, std::size_t n,
         unsigned threads) {
  Data<S>& d = Data<S>::get(n);
  const balcal::ParallelOptions opt{threads, balcal::ParallelOptions{}.min_samples_per_thread};
  const balcal::VectorColumns<S> soa{{d.x.data(), n}, {d.y.data(), n}, {d.z.data(), n}};
  const std::span<const Vector3<S>> aos(d.aos.data(), n);
  const balcal::AttitudeColumns<S> out{{d.a.data(), n},
                                       {d.b.data(), n},
                                       writes_status(kind)
                                           ? std::span<AttitudeStatus>(d.st.data(), n)
                                           : std::span<AttitudeStatus>()};
  const Correction<S>* corr = kind == Kind::balcal_sector  ? &d.sector
                              : kind == Kind::balcal_blend ? &d.blend
                              : kind == Kind::balcal_raw   ? nullptr
                                                           : &d.mean;
  const S zero = S(0);
  for (auto _ : state) {
    const balcal::BatchCounts c =
        balcal::parallel_chunks(n, opt, [&](std::size_t b, std::size_t e) -> balcal::BatchCounts {
          const auto o = out.subrange(b, e);
          switch (kind) {
            case Kind::balcal:
            case Kind::balcal_status:
            case Kind::balcal_sector:
            case Kind::balcal_blend:
            case Kind::balcal_raw:
              if (corr == nullptr) return k.solver->solve(soa.subrange(b, e), o);  // G given
              return layout == Layout::soa ? k.solver->solve(*corr, soa.subrange(b, e), o)
                                           : k.solver->solve(*corr, aos.subspan(b, e - b), o);
            case Kind::memcopy:
            case Kind::memcopy_status:
            case Kind::memcopy_nt: {
              AttitudeStatus* st = o.status.empty() ? nullptr : o.status.data();
              if (kind == Kind::memcopy_nt) {
                k.memory->copy_nt(zero)(d.x.data() + b, d.y.data() + b, d.z.data() + b,
                                        o.inclination_deg.data(), o.toolface_deg.data(), st, e - b);
              } else if (layout == Layout::soa) {
                k.memory->copy(zero)(d.x.data() + b, d.y.data() + b, d.z.data() + b,
                                     o.inclination_deg.data(), o.toolface_deg.data(), st, e - b);
              } else {
                k.memory->copy_aos(zero)(d.aos[b].data(), o.inclination_deg.data(),
                                         o.toolface_deg.data(), st, e - b);
              }
              return {e - b, 0, 0, 0};
            }
            case Kind::plain_loop:
              return plain_loop<S>(d.mean.matrix(), d.aos.data() + b, o.inclination_deg.data(),
                                   o.toolface_deg.data(), e - b);
            case Kind::scalar_api:
              return scalar_api<S>(d.mean, d.aos.data() + b, o.inclination_deg.data(),
                                   o.toolface_deg.data(), e - b);
          }
          return {};
        });
    benchmark::DoNotOptimize(c);
    benchmark::ClobberMemory();
  }
  const double bytes = static_cast<double>(n) *
                       (5.0 * sizeof(S) + (writes_status(kind) ? sizeof(AttitudeStatus) : 0));
  state.counters["samples/s"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["bytes/s"] = benchmark::Counter(
      bytes, benchmark::Counter::kIsIterationInvariantRate, benchmark::Counter::OneK::kIs1024);
  state.SetLabel(std::string(k.solver->name));
}

template <class S>
const char* scalar_name() {
  return sizeof(S) == 8 ? "double" : "float";
}

template <class S>
void add(const std::string& prefix, Kernels k, Kind kind, Layout layout, std::size_t n,
         unsigned threads) {
  const std::string name = prefix + kind_name(kind) + "/" + scalar_name<S>() + "/" +
                           (layout == Layout::soa ? "soa" : "aos") + "/N:" + std::to_string(n) +
                           "/threads:" + std::to_string(threads);
  benchmark::RegisterBenchmark(
      name.c_str(), [=](benchmark::State& st) { run<S>(st, k, kind, layout, n, threads); })
      ->UseRealTime()
      ->Unit(benchmark::kMicrosecond);
}

template <class S>
void register_all(Kernels best) {
  for (std::size_t n : {std::size_t(1000), std::size_t(100000), std::size_t(10000000)}) {
    for (unsigned t : {1u, 2u}) {
      for (Layout l : {Layout::soa, Layout::aos}) {
        for (Kind kind : {Kind::balcal, Kind::balcal_status, Kind::memcopy, Kind::memcopy_status}) {
          add<S>("solve/", best, kind, l, n, t);
        }
      }
      add<S>("solve/", best, Kind::memcopy_nt, Layout::soa, n, t);
      add<S>("solve/", best, Kind::balcal_sector, Layout::soa, n, t);
      add<S>("solve/", best, Kind::balcal_blend, Layout::soa, n, t);
      add<S>("solve/", best, Kind::balcal_raw, Layout::soa, n, t);
      add<S>("solve/", best, Kind::plain_loop, Layout::aos, n, t);
      add<S>("solve/", best, Kind::scalar_api, Layout::aos, n, t);
    }
  }
}

template <class S>
void register_isa() {
  for (const BatchSolver* s : balcal::app::available_batch_solvers()) {
    const Kernels k = kernels_of(s->name);
    for (std::size_t n : {std::size_t(100000), std::size_t(10000000)}) {
      for (unsigned t : {1u, 2u})
        add<S>("isa/" + std::string(s->name) + "/", k, Kind::balcal, Layout::soa, n, t);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  // BALCAL_ISA=<a set's name> in the environment: that set's kernels, when the CPU runs it.
  const char* want = std::getenv("BALCAL_ISA");
  Kernels best = kernels_of(want != nullptr ? want : "auto");
  if (best.solver == nullptr) best = kernels_of("auto");
  benchmark::AddCustomContext("balcal_isa", std::string(best.solver->isa));
  std::string avail;
  for (const BatchSolver* s : balcal::app::available_batch_solvers()) {
    if (!avail.empty()) avail += ',';
    avail += s->name;
  }
  benchmark::AddCustomContext("balcal_isas_available", avail);
  register_all<double>(best);
  register_all<float>(best);
  register_isa<double>();
  register_isa<float>();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
