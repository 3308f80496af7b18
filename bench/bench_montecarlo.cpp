// bench_montecarlo: trials per second of the Monte Carlo engine (src/study/monte_carlo.hpp), i.e.
// simulate → calibrate → evaluate of one turntable session per trial, and the three stages
// separately so that the profile split shows in the output itself, with the floor of the first:
// the normal deviates a session draws, and the simulate stage with the libm trigonometry.
//
// Configurations: "issue" = issue 5's target (6 methods, 10 inclinations 0.5°…5° in 0.5° steps,
// per-set protocol, default model and plan: 73 toolfaces, 4 readings per position); "paper" =
// the paper's plan (default_simulation_plan(): 5 sets). Whole runs at 1 and 2 engine threads,
// real time. Counter: trials/s.
//
// --trials=N sets the trials of one iteration of the whole runs (default 2048 = 32 chunks, about
// a 10⁵-trial run's steady state: with 256 trials, 4 chunks, two threads cost 1.45× as much per
// trial and measured 1.3× one thread instead of 2×); the smoke test passes a few.

#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "study/monte_carlo.hpp"

namespace {

using namespace balcal::app;

std::uint64_t trials_per_iteration = 2048;
/// The evaluation's batch solver (--isa=NAME; default the widest this CPU runs).
const BatchSolver* batch_solver = nullptr;

StudyConfig issue_config() {
  StudyConfig c;
  c.plan.set_inclinations_deg.clear();
  for (int k = 1; k <= 10; ++k) c.plan.set_inclinations_deg.push_back(0.5 * k);
  c.methods = all_methods();
  c.calibration_inclinations_deg = {std::nullopt};
  return c;
}

StudyConfig paper_config() {
  StudyConfig c;
  c.plan = default_simulation_plan();
  c.methods = all_methods();
  c.calibration_inclinations_deg = {std::nullopt};
  return c;
}

StudyConfig config_named(const std::string& name) {
  StudyConfig c = name == "issue" ? issue_config() : paper_config();
  c.solver = batch_solver;
  return c;
}

void set_trials_rate(benchmark::State& state, double trials_per_iter) {
  state.counters["trials/s"] =
      benchmark::Counter(trials_per_iter, benchmark::Counter::kIsIterationInvariantRate);
}

/// The whole engine: run_monte_carlo() with state.range(0) threads.
void whole_run(benchmark::State& state, const std::string& name) {
  StudyConfig c = config_named(name);
  c.trials = trials_per_iteration;
  c.threads = static_cast<unsigned>(state.range(0));
  const StudyLayout layout = build_study_layout(c);
  std::uint64_t seed = c.seed;
  for (auto _ : state) {
    c.seed = seed++;  // new trials every iteration, same cost
    MonteCarloResult r = run_monte_carlo(c, layout);
    benchmark::DoNotOptimize(r.cells.data());
  }
  set_trials_rate(state, static_cast<double>(c.trials));
  state.counters["cells"] = static_cast<double>(layout.cells.size());
}

/// Stage 1: one session simulated (positions × readings per position); with `trig`, that
/// trigonometry instead of the configuration's (StudyConfig::trig, the polynomials).
void stage_simulate(benchmark::State& state, const std::string& name,
                    std::optional<TrigMethod> trig = std::nullopt) {
  StudyConfig c = config_named(name);
  if (trig) c.trig = *trig;
  const StudyLayout layout = build_study_layout(c);
  TrialWorkspace w(layout);
  std::uint64_t k = 0;
  for (auto _ : state) {
    simulate_trial(c, layout, k++, w);
    benchmark::DoNotOptimize(w.readings_x.data());
  }
  set_trials_rate(state, 1.0);
  state.counters["positions"] = static_cast<double>(layout.positions.size());
}

/// Stage 2: every calibration of one session (the session simulated once, outside the loop).
void stage_calibrate(benchmark::State& state, const std::string& name) {
  const StudyConfig c = config_named(name);
  const StudyLayout layout = build_study_layout(c);
  TrialWorkspace w(layout);
  simulate_trial(c, layout, 0, w);
  for (auto _ : state) {
    benchmark::DoNotOptimize(calibrate_trial(layout, w));
    benchmark::ClobberMemory();
  }
  set_trials_rate(state, 1.0);
  state.counters["calibrations"] = static_cast<double>(layout.calibrations.size());
}

/// Stage 3: every cell of one session evaluated (solve and statistics of each sweep).
void stage_evaluate(benchmark::State& state, const std::string& name) {
  const StudyConfig c = config_named(name);
  const StudyLayout layout = build_study_layout(c);
  TrialWorkspace w(layout);
  simulate_trial(c, layout, 0, w);
  calibrate_trial(layout, w);
  for (auto _ : state) {
    evaluate_trial(c, layout, w);
    benchmark::DoNotOptimize(w.stats.data());
    benchmark::ClobberMemory();
  }
  set_trials_rate(state, 1.0);
  state.counters["solves"] = static_cast<double>(layout.cells.size() * layout.toolfaces_deg.size());
}

/// The floor of stage 1: the normal deviates one session draws (4 per position for the turntable,
/// 3 per reading), alone: the Monte Carlo's generator (StudyConfig::normals, the ziggurat) and
/// `balcal simulate`'s (Marsaglia polar, glibc log and sqrt).
void stage_normals(benchmark::State& state, const std::string& name, NormalMethod normals) {
  const StudyConfig c = config_named(name);
  const StudyLayout layout = build_study_layout(c);
  const std::size_t per_trial =
      layout.positions.size() * static_cast<std::size_t>(4 + 3 * c.plan.readings_per_position);
  Rng rng(c.seed, normals);
  for (auto _ : state) {
    double sum = 0;
    for (std::size_t k = 0; k < per_trial; ++k) sum += rng.normal();
    benchmark::DoNotOptimize(sum);
  }
  set_trials_rate(state, 1.0);
  state.counters["normals"] = static_cast<double>(per_trial);
}

void register_all() {
  for (const std::string name : {"issue", "paper"}) {
    benchmark::RegisterBenchmark(("montecarlo/" + name).c_str(),
                                 [name](benchmark::State& s) { whole_run(s, name); })
        ->ArgName("threads")
        ->Arg(1)
        ->Arg(2)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("montecarlo/" + name + "/simulate").c_str(),
                                 [name](benchmark::State& s) { stage_simulate(s, name); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(
        ("montecarlo/" + name + "/simulate/libm").c_str(),
        [name](benchmark::State& s) { stage_simulate(s, name, TrigMethod::libm); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(
        ("montecarlo/" + name + "/simulate/normals").c_str(),
        [name](benchmark::State& s) { stage_normals(s, name, config_named(name).normals); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(
        ("montecarlo/" + name + "/simulate/normals/polar").c_str(),
        [name](benchmark::State& s) { stage_normals(s, name, NormalMethod::polar); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("montecarlo/" + name + "/calibrate").c_str(),
                                 [name](benchmark::State& s) { stage_calibrate(s, name); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("montecarlo/" + name + "/evaluate").c_str(),
                                 [name](benchmark::State& s) { stage_evaluate(s, name); })
        ->Unit(benchmark::kMicrosecond);
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  // Our own option, after Google Benchmark has taken its --benchmark_* flags.
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--trials=", 9) == 0) {
      trials_per_iteration = std::strtoull(argv[i] + 9, nullptr, 10);
      if (trials_per_iteration == 0) trials_per_iteration = 1;
    } else if (std::strncmp(argv[i], "--isa=", 6) == 0) {
      batch_solver = find_batch_solver(argv[i] + 6);
      if (batch_solver == nullptr) {
        std::fprintf(stderr, "bench_montecarlo: --isa=%s: not a set this CPU runs\n", argv[i] + 6);
        return 1;
      }
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::AddCustomContext(
      "batch_solver",
      std::string(batch_solver != nullptr ? batch_solver->name : widest_batch_solver().name));
  register_all();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
