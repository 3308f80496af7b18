#pragma once
/// \file random.hpp
/// The simulator's random numbers: a seeded xoshiro256** generator with uniform and standard
/// normal deviates of our own (never std::normal_distribution, whose output differs between
/// standard libraries), so that a simulated file is regenerable byte for byte from its seed.

#include <array>
#include <cstdint>

namespace balcal::app {

// --- Random numbers ---------------------------------------------------------------------------

/// How Rng::normal() turns uniform bits into standard normal deviates. Both give the exact
/// normal distribution (to the resolution of the 53-bit uniforms), from the same xoshiro256**
/// stream, but different numbers.
enum class NormalMethod {
  /// Marsaglia's polar method (pairs; a log and a square root per pair; 1.27 pairs of uniforms
  /// per pair on average): what `balcal simulate` and the bundled sample data use.
  polar,
  /// Marsaglia & Tsang's ziggurat with 256 layers (Doornik's formulation): one 64-bit draw and a
  /// multiplication 99.3 % of the time, a wedge test (one exp) or the tail (two logs) otherwise.
  /// About 3× faster; the Monte Carlo's default (docs/design.md).
  ziggurat,
};

/// "polar" or "ziggurat".
[[nodiscard]] const char* to_string(NormalMethod method) noexcept;

/// xoshiro256** (Blackman & Vigna), its 256-bit state seeded by splitmix64 from a 64-bit seed,
/// with uniform and standard normal deviates of our own. Same seed, same sequence, everywhere.
class Rng {
 public:
  explicit Rng(std::uint64_t seed, NormalMethod normals = NormalMethod::polar) noexcept;
  /// The next 64 random bits.
  std::uint64_t next_u64() noexcept;
  /// Uniform in [0, 1), 53 random bits.
  double uniform() noexcept;
  /// Standard normal N(0, 1) by the method given to the constructor.
  double normal() noexcept {
    return normals_ == NormalMethod::ziggurat ? normal_ziggurat() : normal_polar();
  }
  /// Standard normal N(0, 1): Marsaglia's polar method; the second deviate of each pair is kept
  /// for the next call.
  double normal_polar() noexcept;
  /// Standard normal N(0, 1): the ziggurat (NormalMethod::ziggurat); no state besides the bits.
  double normal_ziggurat() noexcept;
  [[nodiscard]] NormalMethod normals() const noexcept { return normals_; }

 private:
  std::array<std::uint64_t, 4> state_{};
  double spare_ = 0;
  bool has_spare_ = false;
  NormalMethod normals_ = NormalMethod::polar;
};

}  // namespace balcal::app
