// The Monte Carlo's vectorised session simulation (src/sim/session_kernels.hpp): every instruction
// set this CPU runs gives the scalar simulator's means bit for bit, on the default model and on
// models that reach the kernels' corners (angles beyond ±360°, no encoder, no rounding, a tilt
// beyond the polynomial geometry, non-finite positions), and the deviates are drawn in the
// scalar simulator's order.

#include <catch2/catch.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "isa/batch_solver.hpp"
#include "isa/session_dispatch.hpp"
#include "sim/session_kernels.hpp"
#include "sim/simulate.hpp"
#include "study/monte_carlo.hpp"

using balcal::app::BatchSolver;
using balcal::app::PreparedModel;
using balcal::app::Rng;
using balcal::app::SensorModel;
using balcal::app::SessionBlock;
using balcal::app::SessionKernels;
using balcal::app::TrigMethod;

namespace {

/// Nominal positions: the paper's sweeps and the awkward ones.
struct Positions {
  std::vector<double> inclination_deg;
  std::vector<double> toolface_deg;
};

/// Positions that are not on the vector path: non-finite, an angle beyond 2^44°.
enum class Extra { none, fall_backs };

Positions positions(Extra extra) {
  Positions p;
  const auto add = [&](double i, double t) {
    p.inclination_deg.push_back(i);
    p.toolface_deg.push_back(t);
  };
  add(90, 0);
  add(90, 90);
  add(0, 0);
  for (const double i : {5.004, 1.206, 0.612, 0.0, 45.0, 179.5})
    for (int k = 0; k <= 72; ++k) add(i, 5.0 * k);
  // Beyond ±360°, negative, a multiple of 360° (fmod's signed zero), half-steps of the encoder.
  for (const double t : {-725.0, -720.0, -360.0, -359.991, -0.009, 359.991, 360.0, 720.0, 1234.567,
                         0.009, 0.027, -0.027, 1e5, 5e12})
    add(3.0, t);
  add(-2.0, 10);
  add(400.0, 10);
  if (extra == Extra::fall_backs) {
    add(std::numeric_limits<double>::quiet_NaN(), 10);
    add(3.0, std::numeric_limits<double>::infinity());
    add(3.0, 3e13);  // beyond 2^44: fmod by the scalar code
  }
  // Around the quadrant boundaries of sincos_deg_poly's reduction (45°, 135°, ...: exact with
  // the encoder and positioning noise switched off) and around ±360°.
  for (const double edge : {45.0, 135.0, 225.0, 315.0, 360.0, -45.0, -315.0, 405.0}) {
    double below = edge;
    double above = edge;
    for (int k = 0; k < 3; ++k) {
      below = std::nextafter(below, -1e9);
      above = std::nextafter(above, 1e9);
      add(below, below);
      add(above, above);
    }
    add(edge, edge);
  }
  // An odd count: the last vector is partial.
  add(2.0, 1.0);
  return p;
}

std::vector<double> normals(std::size_t count, int readings, std::uint64_t seed) {
  std::vector<double> z(balcal::app::normals_per_position(readings) * count);
  Rng rng(seed, balcal::app::NormalMethod::ziggurat);
  balcal::app::draw_position_normals(rng, readings, count, z.data());
  return z;
}

struct Means {
  std::vector<double> x, y, z;
  explicit Means(std::size_t n) : x(n), y(n), z(n) {}
};

Means run(balcal::app::SimulateMeansFn kernel, const balcal::app::SessionModel& model,
          const Positions& nominal, int readings, const std::vector<double>& z,
          std::size_t* scalar_positions = nullptr) {
  Positions p;
  for (std::size_t i = 0; i < nominal.inclination_deg.size(); ++i) {
    p.inclination_deg.push_back(
        balcal::app::encoder_angle_deg(model.prepared->model, nominal.inclination_deg[i]));
    p.toolface_deg.push_back(
        balcal::app::encoder_angle_deg(model.prepared->model, nominal.toolface_deg[i]));
  }
  Means out(p.inclination_deg.size());
  const SessionBlock block{.count = p.inclination_deg.size(),
                           .encoder_inclination_deg = p.inclination_deg.data(),
                           .encoder_toolface_deg = p.toolface_deg.data(),
                           .readings = readings,
                           .normals = z.data(),
                           .mean_x = out.x.data(),
                           .mean_y = out.y.data(),
                           .mean_z = out.z.data()};
  const std::size_t scalar = kernel(model, block);
  if (scalar_positions != nullptr) *scalar_positions = scalar;
  return out;
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b) ||
         (std::isnan(a) && std::isnan(b));
}

/// Positions whose means differ from the scalar reference in any bit.
int mismatches(const Means& a, const Means& b) {
  int n = 0;
  for (std::size_t i = 0; i < a.x.size(); ++i) {
    if (!same_bits(a.x[i], b.x[i]) || !same_bits(a.y[i], b.y[i]) || !same_bits(a.z[i], b.z[i])) {
      if (n < 5) {
        UNSCOPED_INFO("position " << i << ": " << a.x[i] << " " << a.y[i] << " " << a.z[i] << " vs "
                                  << b.x[i] << " " << b.y[i] << " " << b.z[i]);
      }
      ++n;
    }
  }
  return n;
}

/// Components of `session` (mean readings, positions in order) that differ in any bit from the
/// means of simulate()'s rows, `readings` consecutive rows per position.
int differences_from_rows(const std::vector<Eigen::Vector3d>& session,
                          const std::vector<balcal::app::SimulatedReading>& rows,
                          std::size_t readings) {
  int different = 0;
  for (std::size_t i = 0; i < session.size(); ++i) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t r = 0; r < readings; ++r) sum += rows[i * readings + r].reading_v;
    const Eigen::Vector3d mean = sum / static_cast<double>(readings);
    for (int k = 0; k < 3; ++k) different += same_bits(mean(k), session[i](k)) ? 0 : 1;
  }
  return different;
}

/// Which positions the vector sets should hand to the scalar code: only the partial last vector
/// (vector), some whole vectors too (some_scalar), or every one (all_scalar). A kernel that fell
/// back everywhere would give the reference's bits too: this checks that it did not.
enum class Path { vector, some_scalar, all_scalar };

void check_every_set(const SensorModel& model, int readings, Extra extra, std::uint64_t seed,
                     Path path) {
  const PreparedModel prepared(model, TrigMethod::polynomial);
  const balcal::app::SessionModel session = balcal::app::session_model(prepared);
  const Positions p = positions(extra);
  const std::size_t n = p.inclination_deg.size();
  const std::vector<double> z = normals(n, readings, seed);
  const Means reference =
      run(&balcal::app::detail::simulate_means_scalar_set, session, p, readings, z);
  for (const SessionKernels* s : balcal::app::session_kernel_sets().available()) {
    INFO("set " << s->name << ", readings " << readings);
    std::size_t scalar = 0;
    CHECK(mismatches(run(s->simulate_means, session, p, readings, z, &scalar), reference) == 0);
    const std::size_t lanes = balcal::app::find_batch_solver(s->name)->width_double;
    if (s->name == "scalar" || lanes == 1) {
      CHECK(scalar == n);
    } else if (path == Path::vector) {
      CHECK(scalar == n % lanes);
    } else if (path == Path::some_scalar) {
      CHECK(scalar > n % lanes);
      CHECK(scalar < n / 2);
    } else {
      CHECK(scalar == n);
    }
  }
}

}  // namespace

TEST_CASE("session kernels: the scalar simulator's means, bit for bit, on every set") {
  SECTION("default model, 4 readings") {
    check_every_set(balcal::app::default_sensor_model(), 4, Extra::none, 1, Path::vector);
  }
  SECTION("default model, 1 and 7 readings") {
    check_every_set(balcal::app::default_sensor_model(), 1, Extra::none, 2, Path::vector);
    check_every_set(balcal::app::default_sensor_model(), 7, Extra::none, 3, Path::vector);
  }
  SECTION("no encoder quantisation, no rounding, a negative harmonic") {
    SensorModel m = balcal::app::default_sensor_model();
    m.encoder_resolution_deg = 0;
    m.output_decimals = -1;
    m.wobble_harmonic = -3;
    m.wobble_phase_deg = -400;
    check_every_set(m, 4, Extra::none, 4, Path::vector);
  }
  SECTION("no encoder, no positioning noise: the reduction's quadrant edges exactly") {
    SensorModel m = balcal::app::default_sensor_model();
    m.encoder_resolution_deg = 0;
    m.inclination_positioning_noise_deg = 0;
    m.toolface_positioning_noise_deg = 0;
    m.wobble_harmonic = 1;
    m.wobble_phase_deg = 0;
    check_every_set(m, 4, Extra::none, 9, Path::vector);
  }
  SECTION("ideal model") {
    check_every_set(balcal::app::ideal_sensor_model(), 4, Extra::none, 5, Path::vector);
  }
  SECTION("large noise, coarse encoder, 2 decimals") {
    SensorModel m = balcal::app::default_sensor_model();
    m.noise_uv_rms = 5e5;
    m.encoder_resolution_deg = 0.5;
    m.output_decimals = 2;
    m.toolface_positioning_noise_deg = 3;
    check_every_set(m, 4, Extra::none, 6, Path::vector);
  }
  SECTION("a tilt beyond 45°: the C library's tilt factors, through the scalar fall-back") {
    SensorModel m = balcal::app::default_sensor_model();
    m.wobble_deg = 50;
    check_every_set(m, 4, Extra::none, 7, Path::all_scalar);
  }
  SECTION("non-finite positions and an angle beyond 2^44°: the scalar fall-back") {
    check_every_set(balcal::app::default_sensor_model(), 4, Extra::fall_backs, 8,
                    Path::some_scalar);
  }
  SECTION("readings beyond 2^52 at the rounding scale: the scalar fall-back") {
    SensorModel m = balcal::app::default_sensor_model();
    m.sensitivity_v_per_g = 1e9;
    m.output_decimals = 12;
    check_every_set(m, 4, Extra::none, 10, Path::all_scalar);
  }
}

TEST_CASE(
    "session kernels: the scalar reference is simulate_position_mean_v(), deviates in its order") {
  const SensorModel model = balcal::app::default_sensor_model();
  const PreparedModel prepared(model, TrigMethod::polynomial);
  const balcal::app::SessionModel session = balcal::app::session_model(prepared);
  const Positions p = positions(Extra::none);
  for (const int readings : {1, 4, 9}) {
    const std::vector<double> z = normals(p.inclination_deg.size(), readings, 11);
    const Means kernel =
        run(&balcal::app::detail::simulate_means_scalar_set, session, p, readings, z);
    Rng rng(11, balcal::app::NormalMethod::ziggurat);
    int different = 0;
    for (std::size_t i = 0; i < p.inclination_deg.size(); ++i) {
      const Eigen::Vector3d m = balcal::app::simulate_position_mean_v(
          prepared, p.inclination_deg[i], p.toolface_deg[i], readings, rng);
      if (!same_bits(m(0), kernel.x[i]) || !same_bits(m(1), kernel.y[i]) ||
          !same_bits(m(2), kernel.z[i]))
        ++different;
    }
    INFO("readings " << readings);
    CHECK(different == 0);
  }
}

TEST_CASE("session kernels: the Monte Carlo's session is simulate()'s, on every set") {
  balcal::app::StudyConfig c;
  c.plan.set_inclinations_deg = {0.5, 1.5, 3.0};
  c.trials = 1;
  const balcal::app::StudyLayout layout = balcal::app::build_study_layout(c);
  balcal::app::SimulationPlan plan = c.plan;
  plan.tc_positions = true;
  const auto rows = balcal::app::simulate(c.model, plan, balcal::app::trial_seed(c.seed, 2),
                                          {.normals = c.normals, .trig = c.trig});
  const auto readings = static_cast<std::size_t>(plan.readings_per_position);
  REQUIRE(rows.size() == layout.positions.size() * readings);
  for (const BatchSolver* s : balcal::app::available_batch_solvers()) {
    c.solver = s;
    INFO("set " << s->name);
    CHECK(differences_from_rows(balcal::app::simulate_session(c, layout, 2), rows, readings) == 0);
  }
}

TEST_CASE("session kernels: a workspace reused across trials and models, and the scalar path") {
  const auto session_of = [](const balcal::app::StudyConfig& c,
                             const balcal::app::StudyLayout& layout, balcal::app::TrialWorkspace& w,
                             std::uint64_t trial) {
    balcal::app::simulate_trial(c, layout, trial, w);
    return w.session();
  };
  balcal::app::StudyConfig a;
  a.plan.set_inclinations_deg = {0.5, 2.0};
  balcal::app::StudyConfig b = a;
  b.model.encoder_resolution_deg = 0.5;  // the cached encoder angles must follow
  const balcal::app::StudyLayout layout = balcal::app::build_study_layout(a);
  balcal::app::TrialWorkspace w(layout);
  const auto a1 = session_of(a, layout, w, 1);
  const auto b1 = session_of(b, layout, w, 1);
  const auto a2 = session_of(a, layout, w, 2);
  CHECK(a1 == balcal::app::simulate_session(a, layout, 1));
  CHECK(b1 == balcal::app::simulate_session(b, layout, 1));
  CHECK(a2 == balcal::app::simulate_session(a, layout, 2));
  CHECK(a1 != b1);
  // More readings than 64 positions' deviates fit in a block: fewer positions per block, still
  // simulate()'s means; and the scalar simulator's geometry (TrigMethod::libm) likewise.
  for (const balcal::app::TrigMethod trig :
       {balcal::app::TrigMethod::polynomial, balcal::app::TrigMethod::libm}) {
    INFO("trig " << balcal::app::to_string(trig));
    balcal::app::StudyConfig many = a;
    many.plan.readings_per_position = 100;
    many.trig = trig;
    const balcal::app::StudyLayout many_layout = balcal::app::build_study_layout(many);
    balcal::app::SimulationPlan plan = many.plan;
    plan.tc_positions = true;
    const auto rows = balcal::app::simulate(many.model, plan, balcal::app::trial_seed(many.seed, 0),
                                            {.normals = many.normals, .trig = many.trig});
    const std::vector<Eigen::Vector3d> session =
        balcal::app::simulate_session(many, many_layout, 0);
    const auto readings = static_cast<std::size_t>(plan.readings_per_position);
    REQUIRE(rows.size() == session.size() * readings);
    CHECK(differences_from_rows(session, rows, readings) == 0);
  }
}

namespace {

bool same_series(const balcal::SeriesStats<double>& a, const balcal::SeriesStats<double>& b) {
  return a.count == b.count && same_bits(a.mean, b.mean) &&
         same_bits(a.peak_to_peak, b.peak_to_peak) && same_bits(a.std_dev, b.std_dev) &&
         same_bits(a.rms, b.rms) && same_bits(a.max_abs, b.max_abs) && same_bits(a.min, b.min) &&
         same_bits(a.max, b.max);
}

bool same_stats(const balcal::ErrorStats<double>& a, const balcal::ErrorStats<double>& b) {
  return same_series(a.inclination_error_deg, b.inclination_error_deg) &&
         same_series(a.toolface_error_deg, b.toolface_error_deg) &&
         a.point_count == b.point_count &&
         a.toolface_undefined_count == b.toolface_undefined_count &&
         a.rejected_count == b.rejected_count;
}

}  // namespace

TEST_CASE("session kernels: the sweeps' statistics are ErrorAccumulator's, bit for bit") {
  using balcal::AttitudeStatus;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const std::size_t cells :
       {std::size_t{1}, std::size_t{7}, std::size_t{8}, std::size_t{9}, std::size_t{60}}) {
    const std::size_t sweep = 73;
    // The references: toolfaces 0..360 and a few awkward ones (beyond ±360°: the fmod path,
    // non-finite: left out of dT).
    std::vector<double> toolface_ref(sweep);
    for (std::size_t t = 0; t < sweep; ++t) toolface_ref[t] = 5.0 * static_cast<double>(t);
    toolface_ref[3] = 1000.5;
    toolface_ref[4] = -5000.25;
    toolface_ref[5] = 1e50;
    toolface_ref[6] = nan;
    toolface_ref[7] = inf;
    toolface_ref[8] = -inf;
    std::vector<double> inclination_ref(cells);
    for (std::size_t c = 0; c < cells; ++c) inclination_ref[c] = 0.5 * static_cast<double>(c + 1);
    if (cells > 3) {
      inclination_ref[1] = 0.0;   // toolface undefined at the reference
      inclination_ref[2] = nan;   // every point rejected
      inclination_ref[3] = -1.0;  // toolface undefined at the reference
    }
    if (cells > 4) inclination_ref[4] = inf;  // every point rejected
    // Solved points: cells laid out with gaps (first[] not c·sweep), a status mix.
    const std::size_t stride = sweep + 5;
    std::vector<double> solved_i(cells * stride);
    std::vector<double> solved_t(cells * stride);
    std::vector<AttitudeStatus> status(cells * stride, AttitudeStatus::ok);
    std::vector<std::size_t> first(cells);
    Rng rng(99, balcal::app::NormalMethod::ziggurat);
    for (std::size_t c = 0; c < cells; ++c) {
      first[c] = c * stride + 2;
      for (std::size_t t = 0; t < sweep; ++t) {
        const std::size_t at = first[c] + t;
        solved_i[at] = inclination_ref[c] + 0.01 * rng.normal();
        solved_t[at] = std::fmod(toolface_ref[t] + 3 * rng.normal() + 720.0, 360.0);
        if (!std::isfinite(solved_t[at])) solved_t[at] = 359.9;
        const double u = rng.uniform();
        if (u < 0.05) {
          status[at] = AttitudeStatus::toolface_undefined;
          solved_t[at] = 0;
        } else if (u < 0.08) {
          status[at] = AttitudeStatus::non_finite_input;
          solved_i[at] = solved_t[at] = nan;
        } else if (u < 0.10) {
          status[at] = AttitudeStatus::zero_vector;
          solved_i[at] = solved_t[at] = 0;
        } else if (u < 0.11) {
          solved_t[at] = 359.99999999999994;  // just below 360: wraps to −0.00…
        }
      }
    }
    if (cells > 5) {
      // An ok status with non-finite angles: counted, as ErrorAccumulator counts them.
      solved_t[first[5] + 10] = inf;
      solved_i[first[5] + 11] = nan;
      solved_t[first[5] + 12] = nan;
    }
    std::vector<balcal::ErrorStats<double>> reference(cells);
    for (std::size_t c = 0; c < cells; ++c) {
      balcal::ErrorAccumulator<double> acc;
      for (std::size_t t = 0; t < sweep; ++t) {
        const std::size_t at = first[c] + t;
        acc.add(inclination_ref[c], toolface_ref[t], {solved_i[at], solved_t[at], status[at]});
      }
      reference[c] = acc.result();
    }
    for (const SessionKernels* s : balcal::app::session_kernel_sets().available()) {
      std::vector<balcal::ErrorStats<double>> out(cells);
      s->accumulate_sweeps({.cells = cells,
                            .sweep = sweep,
                            .first = first.data(),
                            .inclination_ref_deg = inclination_ref.data(),
                            .toolface_ref_deg = toolface_ref.data(),
                            .solved_inclination_deg = solved_i.data(),
                            .solved_toolface_deg = solved_t.data(),
                            .solved_status = status.data(),
                            .out = out.data()});
      int different = 0;
      for (std::size_t c = 0; c < cells; ++c) different += same_stats(out[c], reference[c]) ? 0 : 1;
      INFO("set " << s->name << ", " << cells << " cells");
      CHECK(different == 0);
    }
    // The test data reach every branch: rejected points, undefined toolfaces, counted ones.
    if (cells == 60) {
      CHECK(reference[2].rejected_count == static_cast<int>(sweep));
      CHECK(reference[1].toolface_error_deg.count == 0);
      CHECK(reference[10].toolface_undefined_count > 0);
      CHECK(reference[10].rejected_count > 0);
      CHECK(reference[10].toolface_error_deg.count > 50);
    }
  }
}
