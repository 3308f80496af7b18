// bench_stats: ErrorAccumulator throughput (points/s) — one paper set of 73 toolfaces, and long
// series — and the cost of result(). float and double.

#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "balcal/balcal.hpp"

namespace {

template <class S>
struct Points {
  std::vector<S> inc_ref, tf_ref;
  std::vector<balcal::AttitudeDeg<S>> solved;
  explicit Points(std::size_t n) {
    std::mt19937_64 rng(7);
    std::normal_distribution<double> noise(0.0, 0.05);
    for (std::size_t i = 0; i < n; ++i) {
      const S inc = S(1.206);
      const S tf = S(5 * (i % 73));
      inc_ref.push_back(inc);
      tf_ref.push_back(tf);
      const auto st =
          i % 1000 == 999 ? balcal::AttitudeStatus::toolface_undefined : balcal::AttitudeStatus::ok;
      solved.push_back({static_cast<S>(inc + noise(rng) * 0.1),
                        balcal::wrap_deg_360(static_cast<S>(tf + noise(rng))), st});
    }
  }
};

template <class S>
void accumulate(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const Points<S> p(n);
  for (auto _ : state) {
    balcal::ErrorAccumulator<S> acc;
    for (std::size_t i = 0; i < n; ++i) acc.add(p.inc_ref[i], p.tf_ref[i], p.solved[i]);
    auto r = acc.result();
    benchmark::DoNotOptimize(r);
  }
  state.counters["points/s"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
}

template <class S>
void result_only(benchmark::State& state) {
  const Points<S> p(73);
  balcal::ErrorAccumulator<S> acc;
  for (std::size_t i = 0; i < 73; ++i) acc.add(p.inc_ref[i], p.tf_ref[i], p.solved[i]);
  for (auto _ : state) {
    auto r = acc.result();
    benchmark::DoNotOptimize(r);
  }
  state.counters["results/s"] =
      benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

BENCHMARK_TEMPLATE(accumulate, double)->Name("stats/accumulate/double")->Arg(73)->Arg(100000);
BENCHMARK_TEMPLATE(accumulate, float)->Name("stats/accumulate/float")->Arg(73)->Arg(100000);
BENCHMARK_TEMPLATE(result_only, double)->Name("stats/result/double");
BENCHMARK_TEMPLATE(result_only, float)->Name("stats/result/float");

BENCHMARK_MAIN();
