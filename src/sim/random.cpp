/// \file random.cpp
/// The simulator's random numbers (random.hpp): xoshiro256**, the polar method and the ziggurat.

#include "sim/random.hpp"

#include <array>
#include <cmath>

#include "sim/session_kernels.hpp"

namespace balcal::app {

// --- The generator -------------------------------------------------------------------------------

namespace {

std::uint64_t splitmix64(std::uint64_t& x) noexcept {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }

}  // namespace

const char* to_string(NormalMethod method) noexcept {
  return method == NormalMethod::ziggurat ? "ziggurat" : "polar";
}

Rng::Rng(std::uint64_t seed, NormalMethod normals) noexcept : normals_(normals) {
  std::uint64_t x = seed;
  for (std::uint64_t& s : state_) s = splitmix64(x);
}

std::uint64_t Rng::next_u64() noexcept {
  const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
  const std::uint64_t t = state_[1] << 17;
  state_[2] ^= state_[0];
  state_[3] ^= state_[1];
  state_[1] ^= state_[2];
  state_[0] ^= state_[3];
  state_[2] ^= t;
  state_[3] = rotl(state_[3], 45);
  return result;
}

double Rng::uniform() noexcept { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

double Rng::normal_polar() noexcept {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u = 0;
  double v = 0;
  double s = 0;
  do {
    u = 2 * uniform() - 1;
    v = 2 * uniform() - 1;
    s = u * u + v * v;
  } while (s >= 1 || s == 0);
  const double f = std::sqrt(-2 * std::log(s) / s);
  spare_ = v * f;
  has_spare_ = true;
  return u * f;
}

namespace {

/// The ziggurat's layers (Marsaglia & Tsang 2000, 256 layers; Doornik 2005's layout): layer i
/// spans |x| < x[i] between the heights f(x[i]) and f(x[i+1]), f(x) = exp(−x²/2), all of area V;
/// x[1] = R is where the tail starts, x[0] = V/f(R) the width of a rectangle of the base
/// layer's area (its rectangle below f(R) up to R plus the tail beyond), x[256] = 0. Computed
/// once with the C library's exp, log and sqrt, as the polar method depends on its log.
struct ZigguratTables {
  static constexpr int layers = 256;
  static constexpr double r = 3.6541528853610088;
  static constexpr double v = 0.00492867323399;
  std::array<double, layers + 1> x{};
  std::array<double, layers + 1> f{};
  std::array<double, layers> ratio{};  ///< x[i+1]/x[i]: |u| below it is inside the rectangle

  ZigguratTables() noexcept {
    const auto density = [](double t) { return std::exp(-0.5 * t * t); };
    x[0] = v / density(r);
    x[1] = r;
    x[layers] = 0;
    for (int i = 2; i < layers; ++i)
      x[i] = std::sqrt(-2 * std::log(v / x[i - 1] + density(x[i - 1])));
    for (int i = 0; i <= layers; ++i) f[i] = density(x[i]);
    for (int i = 0; i < layers; ++i) ratio[i] = x[i + 1] / x[i];
  }
};

const ZigguratTables& ziggurat_tables() noexcept {
  static const ZigguratTables tables;
  return tables;
}

}  // namespace

namespace {

/// The ziggurat beyond its rectangles (0.7 % of the draws): the tail or a wedge for the first
/// draw (layer i, u), then whole draws until one is accepted. Out of line, so that the common
/// case inlines.
[[gnu::noinline]] double ziggurat_outside_rectangles(Rng& rng, int i, double u) noexcept {
  const ZigguratTables& t = ziggurat_tables();
  for (;;) {
    if (i == 0) {
      // The tail beyond R (Marsaglia 1964): R − log(U₁)/R, accepted with probability
      // exp(−(x − R)²/2); U in (0, 1].
      double x = 0;
      double y = 0;
      do {
        x = std::log(1 - rng.uniform()) / ZigguratTables::r;
        y = std::log(1 - rng.uniform());
      } while (-2 * y < x * x);
      return u < 0 ? x - ZigguratTables::r : ZigguratTables::r - x;
    }
    // The wedge between the rectangle and the curve: a uniform height in the layer.
    const double z = u * t.x[i];
    if (t.f[i] + rng.uniform() * (t.f[i + 1] - t.f[i]) < std::exp(-0.5 * z * z)) return z;
    // Rejected: a new draw, as below.
    const std::uint64_t bits = rng.next_u64();
    i = static_cast<int>(bits & 0xff);
    u = 2 * (static_cast<double>(bits >> 11) * 0x1.0p-53) - 1;
    if (std::abs(u) < t.ratio[i]) return u * t.x[i];
  }
}

/// Rng::normal_ziggurat(), inlined into the simulator's loops.
[[gnu::always_inline]] inline double ziggurat_normal(Rng& rng) noexcept {
  const ZigguratTables& t = ziggurat_tables();
  // One draw: the layer from the low 8 bits, u uniform in [−1, 1) from the top 53 (disjoint
  // bits: independent).
  const std::uint64_t bits = rng.next_u64();
  const int i = static_cast<int>(bits & 0xff);
  const double u = 2 * (static_cast<double>(bits >> 11) * 0x1.0p-53) - 1;
  if (std::abs(u) < t.ratio[i]) return u * t.x[i];  // inside the layer's rectangle: 99.3 %
  return ziggurat_outside_rectangles(rng, i, u);
}

/// Rng::normal(), with the ziggurat inlined.
[[gnu::always_inline]] inline double normal_of(Rng& rng) noexcept {
  return rng.normals() == NormalMethod::ziggurat ? ziggurat_normal(rng) : rng.normal_polar();
}

}  // namespace

double Rng::normal_ziggurat() noexcept { return ziggurat_normal(*this); }

// --- A session block's deviates (session_kernels.hpp) --------------------------------------------

void draw_position_normals(Rng& rng, int readings, std::size_t positions, double* out) noexcept {
  const std::size_t per = normals_per_position(readings);
  for (std::size_t p = 0; p < positions; ++p) {
    for (std::size_t k = 0; k < per; ++k) out[k * positions + p] = normal_of(rng);
  }
}

}  // namespace balcal::app
