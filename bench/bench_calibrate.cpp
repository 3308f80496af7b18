// bench_calibrate: corrections built per second, per method (TC, BC, ABC, EABC, EABC-blend,
// EABC-mean, LS), float and double: balcal::calibrate() from averaged readings of a sensor with
// bias, scale and misalignment. Counter: corrections/s.

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "balcal/balcal.hpp"

namespace {

using balcal::Design;
using balcal::Matrix3;
using balcal::Vector3;

template <class S>
std::vector<Vector3<S>> readings_of(const Design<S>& d) {
  Matrix3<double> k;
  k << 5.01, 0.012, -0.008, -0.006, 4.98, 0.015, 0.004, -0.011, 5.02;
  const Vector3<double> b(0.021, -0.017, 0.009);
  std::vector<Vector3<S>> r;
  for (int i = 0; i < d.position_count; ++i) {
    const auto& p = d.positions[static_cast<std::size_t>(i)];
    r.push_back((k * balcal::gravity_vector_deg<double>(p.inclination_deg, p.toolface_deg) + b)
                    .template cast<S>());
  }
  return r;
}

template <class S>
void calibrate(benchmark::State& state, Design<S> design) {
  const std::vector<Vector3<S>> r = readings_of(design);
  const std::span<const Vector3<S>> readings(r);
  for (auto _ : state) {
    auto result = balcal::calibrate<S>(design, readings);
    benchmark::DoNotOptimize(result);
  }
  state.counters["corrections/s"] =
      benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
}

template <class S>
void register_all(const char* scalar) {
  const S ic = S(1.206);
  const Design<S> designs[] = {balcal::tc_design<S>(),           balcal::bc_design<S>(ic),
                               balcal::abc_design<S>(ic),        balcal::eabc_design<S>(ic),
                               balcal::eabc_blend_design<S>(ic), balcal::eabc_mean_design<S>(ic),
                               balcal::ls_design<S>(ic)};
  for (const Design<S>& d : designs) {
    const std::string name = std::string("calibrate/") + d.name + "/" + scalar;
    benchmark::RegisterBenchmark(name.c_str(), [d](benchmark::State& st) { calibrate<S>(st, d); });
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all<double>("double");
  register_all<float>("float");
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
