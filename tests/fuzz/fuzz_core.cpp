// libFuzzer target: the header-only core on arbitrary readings and designs, in float and double.
// calibrate (every factory, random equiangular designs, raw designs with arbitrary groups and
// rules, arbitrary limits, ReadingAverager), Correction::apply / sector_of, solve_attitude_deg/rad,
// gravity_vector_deg and ErrorAccumulator. A crash, a sanitizer report, or a non-finite value
// reported as ok is a finding (docs/reliability.md):
//   - calibrate ok  <=>  a correction is returned, and then its matrix, every group matrix, their
//     condition numbers and relative determinants are finite;
//   - a solved attitude with status ok has I in [0°, 180°] and T in [0°, 360°), both finite;
//     toolface_undefined still has a finite I in [0°, 180°];
//   - sector_of is −1 or a group index;
//   - the statistics of a set fed with valid reference attitudes (I in [0°, 180°], finite T, the
//     domain the CSV reader admits) have finite figures whenever their count allows them.
//
// Input layout (read from the front; missing bytes read as zero, so every input is valid):
//   byte 0: bit 0 scalar (0 double, 1 float); bits 1-3 reading mode; bits 4-7 design kind
//   then the parameters of the design, the sensor and the readings, as raw 8-byte doubles or
//   single bytes, in the order the code below asks for them.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>

#include "balcal/balcal.hpp"

namespace {

[[noreturn]] void finding(const char* what, double a = 0, double b = 0) {
  std::fprintf(stderr, "fuzz_core: %s (%.17g, %.17g)\n", what, a, b);
  std::abort();
}

/// Reads the input from the front; past the end every value is zero.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) noexcept : data_(data), size_(size) {}
  std::uint8_t u8() noexcept { return pos_ < size_ ? data_[pos_++] : 0; }
  /// Any double, NaN and infinities included: the raw bit pattern.
  double f64() noexcept {
    std::uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) bits |= static_cast<std::uint64_t>(u8()) << (8 * i);
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  /// A finite double in [lo, hi], from 2 bytes (a 1/65535 grid): for realistic parameters.
  double in(double lo, double hi) noexcept {
    const unsigned v = static_cast<unsigned>(u8()) | (static_cast<unsigned>(u8()) << 8);
    return lo + (hi - lo) * static_cast<double>(v) / 65535.0;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

template <class S>
bool finite_matrix(const balcal::Matrix3<S>& m) noexcept {
  return m.allFinite();
}

template <class S>
void check_attitude(const balcal::AttitudeDeg<S>& a) {
  using balcal::AttitudeStatus;
  if (a.status == AttitudeStatus::ok || a.status == AttitudeStatus::toolface_undefined) {
    if (!std::isfinite(a.inclination_deg) || a.inclination_deg < S(0) || a.inclination_deg > S(180))
      finding("solved inclination out of [0, 180] or non-finite", a.inclination_deg);
  }
  if (a.status == AttitudeStatus::ok) {
    if (!std::isfinite(a.toolface_deg) || a.toolface_deg < S(0) || a.toolface_deg >= S(360))
      finding("solved toolface out of [0, 360) or non-finite with status ok", a.toolface_deg);
  }
}

template <class S>
void check_attitude_rad(const balcal::AttitudeRad<S>& a) {
  constexpr S two_pi = S(2) * std::numbers::pi_v<S>;
  if (a.inclination_valid() && (!std::isfinite(a.inclination_rad) || a.inclination_rad < S(0) ||
                                a.inclination_rad > std::numbers::pi_v<S>))
    finding("solved inclination (rad) out of [0, pi]", a.inclination_rad);
  if (a.toolface_valid() &&
      (!std::isfinite(a.toolface_rad) || a.toolface_rad < S(0) || a.toolface_rad >= two_pi))
    finding("solved toolface (rad) out of [0, 2pi) with status ok", a.toolface_rad);
}

template <class S>
void check_series(const balcal::SeriesStats<S>& s) {
  if (s.count < 1) return;
  for (const S v : {s.mean, s.peak_to_peak, s.rms, s.max_abs, s.min, s.max})
    if (!std::isfinite(v)) finding("non-finite statistic of a non-empty series", v, s.count);
  if (s.count >= 2 && !std::isfinite(s.std_dev))
    finding("non-finite standard deviation of 2+ points", s.std_dev, s.count);
  if (s.peak_to_peak < S(0)) finding("negative peak-to-peak", s.peak_to_peak);
}

/// A valid reference inclination in [0°, 180°] from an arbitrary double (the CSV reader's domain).
template <class S>
S reference_inclination(double v) noexcept {
  if (!std::isfinite(v)) return S(0);
  return static_cast<S>(std::fmod(std::abs(v), 180.0));
}

/// A finite reference toolface, any magnitude a float holds.
template <class S>
S reference_toolface(double v) noexcept {
  if (!std::isfinite(v)) return S(0);
  return static_cast<S>(std::clamp(v, -1e30, 1e30));
}

template <class S>
balcal::Design<S> make_design(unsigned kind, Bytes& in) {
  const S ic = static_cast<S>(in.in(-1.0, 181.0));
  switch (kind) {
    case 0: return balcal::tc_design<S>();
    case 1: return balcal::bc_design<S>(ic);
    case 2: return balcal::abc_design<S>(ic);
    case 3: return balcal::eabc_mean_design<S>(ic);
    case 4: return balcal::eabc_design<S>(ic);
    case 5: return balcal::ls_design<S>(ic);
    case 6: {  // the generic equiangular design, any parameters (invalid ones give an empty one)
      const int n = static_cast<int>(in.u8()) - 8;
      const S phase = static_cast<S>(in.in(-2.0, 2.0));
      const int group_size = static_cast<int>(in.u8() % 80);
      const auto rule = static_cast<balcal::CombineRule>(in.u8() % 4);
      return balcal::equiangular_design<S>(ic, n, phase, group_size, rule);
    }
    case 7: {  // least squares over arbitrary positions, angles any double
      std::array<balcal::Position<S>, balcal::max_design_positions + 4> p{};
      const std::size_t n = in.u8() % p.size();
      for (std::size_t i = 0; i < n; ++i)
        p[i] = {static_cast<S>(in.f64()), static_cast<S>(in.f64())};
      return balcal::ls_design<S>(std::span<const balcal::Position<S>>(p.data(), n));
    }
    default: {  // a raw design: any counts, group indices and rule (calibrate must reject junk)
      balcal::Design<S> d;
      d.name = "raw";
      d.position_count = static_cast<int>(in.u8()) - 16;
      const int stored = std::clamp(d.position_count, 0, balcal::max_design_positions);
      for (int i = 0; i < stored; ++i)
        d.positions[static_cast<std::size_t>(i)] = {static_cast<S>(in.in(-10.0, 190.0)),
                                                    static_cast<S>(in.in(-400.0, 800.0))};
      d.group_count = static_cast<int>(in.u8() % 40) - 4;
      const int groups = std::clamp(d.group_count, 0, balcal::max_design_groups);
      for (int g = 0; g < groups; ++g)
        for (int k = 0; k < 3; ++k)
          d.groups[static_cast<std::size_t>(g)][static_cast<std::size_t>(k)] =
              static_cast<int>(in.u8()) - 32;
      d.rule = static_cast<balcal::CombineRule>(in.u8() % 4);
      d.sector_origin_deg = static_cast<S>(in.in(-720.0, 720.0));
      return d;
    }
  }
}

template <class S>
void check_calibration(const balcal::CalibrationResult<S>& r) {
  if (r.ok() != r.correction.has_value()) finding("status ok differs from a correction present");
  if (!r.ok()) return;
  const balcal::Correction<S>& c = *r.correction;
  if (!finite_matrix(c.matrix())) finding("non-finite correction matrix reported as ok");
  if (!std::isfinite(c.condition()) || c.condition() < S(0))
    finding("non-finite condition number reported as ok", c.condition());
  if (c.group_count() < 0 || c.group_count() > balcal::max_design_groups)
    finding("group count out of range", c.group_count());
  for (int g = 0; g < c.group_count(); ++g) {
    if (!finite_matrix(c.group_matrix(g))) finding("non-finite group matrix reported as ok", g);
    if (!std::isfinite(c.group_condition(g)) || !std::isfinite(c.group_relative_det(g)))
      finding("non-finite group figure reported as ok", c.group_condition(g),
              c.group_relative_det(g));
  }
}

template <class S>
void run(std::uint8_t head, Bytes& in) {
  using balcal::Vector3;
  const unsigned mode = (head >> 1) & 7u;
  const balcal::Design<S> design = make_design<S>(head >> 4, in);
  const int n = std::clamp(design.position_count, 0, balcal::max_design_positions);

  // A sensor M = scale·(K·g + b): near-identity K and small b give readings that calibrate, so
  // the apply and sector paths are reached; raw modes give anything at all.
  balcal::Matrix3<S> K = balcal::Matrix3<S>::Identity();
  Vector3<S> b = Vector3<S>::Zero();
  const double spread = mode == 0 ? 0.05 : 1.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) K(i, j) += static_cast<S>(in.in(-spread, spread));
  for (int i = 0; i < 3; ++i) b(i) = static_cast<S>(in.in(-0.01, 0.01));
  const S scale = static_cast<S>(mode == 0 ? in.in(0.5, 5.0) : in.in(-1e3, 1e3));

  std::array<Vector3<S>, balcal::max_design_positions> readings{};
  for (int i = 0; i < n; ++i) {
    const balcal::Position<S>& p = design.positions[static_cast<std::size_t>(i)];
    Vector3<S> m = scale * (K * balcal::gravity_vector_deg(p.inclination_deg, p.toolface_deg) + b);
    if (mode >= 4) {  // raw: every component any double (NaN, infinities, subnormals, huge)
      for (int k = 0; k < 3; ++k) m(k) = static_cast<S>(in.f64());
    } else if (mode >= 2) {  // noise on the model
      for (int k = 0; k < 3; ++k) m(k) += static_cast<S>(in.in(-1e-3, 1e-3));
    }
    readings[static_cast<std::size_t>(i)] = m;
  }

  balcal::CalibrationLimits<S> limits;
  if (in.u8() & 1) {
    limits.max_condition = static_cast<S>(in.f64());
    limits.min_relative_det = static_cast<S>(in.f64());
  }
  // The reading count must match the design; sometimes it deliberately does not.
  const std::size_t count = (in.u8() & 7) == 0
                                ? static_cast<std::size_t>(in.u8()) % (readings.size() + 1)
                                : static_cast<std::size_t>(n);
  const balcal::CalibrationResult<S> r =
      balcal::calibrate(design, std::span<const Vector3<S>>(readings.data(), count), limits);
  check_calibration(r);

  // The averager: four readings per position (some left out), the same design.
  balcal::ReadingAverager<S> avg;
  const unsigned skip = in.u8();
  for (int i = 0; i < n; ++i) {
    if (skip != 0 && static_cast<unsigned>(i) == skip % 80) continue;
    for (int k = 0; k < 4; ++k) (void)avg.add(i, readings[static_cast<std::size_t>(i)]);
  }
  (void)avg.add(static_cast<int>(in.u8()) - 128, Vector3<S>::Ones());  // out of range: ignored
  check_calibration(avg.calibrate(design, limits));

  // Apply and solve: the design's own positions and arbitrary vectors; the statistics of both.
  balcal::ErrorAccumulator<S> acc;
  for (int k = 0; k < 24; ++k) {
    Vector3<S> m;
    double ref_i = 0;
    double ref_t = 0;
    if (k < n) {
      m = readings[static_cast<std::size_t>(k)];
      ref_i = design.positions[static_cast<std::size_t>(k)].inclination_deg;
      ref_t = design.positions[static_cast<std::size_t>(k)].toolface_deg;
    } else {
      for (int j = 0; j < 3; ++j) m(j) = static_cast<S>(in.f64());
      ref_i = in.f64();
      ref_t = in.f64();
    }
    const Vector3<S> g = r.ok() ? r.correction->apply(m) : m;
    if (r.ok()) {
      const int sector = r.correction->sector_of(m);
      if (sector < -1 || sector >= r.correction->group_count())
        finding("sector out of range", sector, r.correction->group_count());
    }
    const balcal::AttitudeDeg<S> a = balcal::solve_attitude_deg<S>(g);
    check_attitude(a);
    check_attitude_rad(balcal::solve_attitude_rad<S>(g));
    acc.add(reference_inclination<S>(ref_i), reference_toolface<S>(ref_t), a);

    // The forward model: finite angles give a finite unit vector.
    const S ai = static_cast<S>(std::isfinite(ref_i) ? std::clamp(ref_i, -1e30, 1e30) : 0.0);
    const S at = static_cast<S>(std::isfinite(ref_t) ? std::clamp(ref_t, -1e30, 1e30) : 0.0);
    const Vector3<S> u = balcal::gravity_vector_deg(ai, at);
    if (!u.allFinite() || std::abs(u.norm() - S(1)) > S(1e-3))
      finding("gravity vector of finite angles is not a finite unit vector", ai, at);
    const S w360 = balcal::wrap_deg_360(at);
    const S w180 = balcal::wrap_deg_180(at);
    if (!(w360 >= S(0) && w360 < S(360))) finding("wrap_deg_360 out of [0, 360)", at, w360);
    if (!(w180 > S(-180) && w180 <= S(180))) finding("wrap_deg_180 out of (-180, 180]", at, w180);
  }
  const balcal::ErrorStats<S> stats = acc.result();
  check_series(stats.inclination_error_deg);
  check_series(stats.toolface_error_deg);
  if (stats.inclination_error_deg.count + stats.rejected_count != stats.point_count)
    finding("statistics lost a point", stats.point_count);
}

}  // namespace

// Compiled twice (tests/fuzz/CMakeLists.txt): with BALCAL_FUZZ_CORE_FLOAT the float half, else
// the double half and the entry point. The two instantiations of run() are nearly all of the
// target's compile time, and so compile in parallel.
void fuzz_core_run_float(const std::uint8_t* data, std::size_t size);

#ifdef BALCAL_FUZZ_CORE_FLOAT
void fuzz_core_run_float(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  const std::uint8_t head = in.u8();
  run<float>(head, in);
}
#else
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  const std::uint8_t head = in.u8();
  if (head & 1) {
    fuzz_core_run_float(data, size);
  } else {
    run<double>(head, in);
  }
  return 0;
}
#endif
