#pragma once
/// \file cpu_features.hpp
/// What the running CPU can execute, for the run-time choice of the batch kernels
/// (isa_dispatch.hpp), and the list of the instruction sets that need a CPU test. The kernels are
/// compiled for the x86-64 micro-architecture levels: v3 (-march=x86-64-v3: AVX, AVX2, FMA,
/// BMI1/2, F16C, LZCNT, MOVBE) and v4 (-march=x86-64-v4: v3 and AVX-512 F/CD/DQ/BW/VL). A level
/// counts only when the operating system saves its registers, which the compiler's CPU check
/// includes (XGETBV).

#include <string_view>

namespace balcal::app {

/// True when the CPU and the OS run code built with -march=x86-64-v3.
[[nodiscard]] inline bool cpu_has_x86_64_v3() noexcept {
#if (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__)
  __builtin_cpu_init();
#if defined(__clang__)
  // Clang 14 knows neither the level names nor "f16c" and "movbe": the features it knows.
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
         __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2");
#else
  return __builtin_cpu_supports("x86-64-v3") != 0;
#endif
#else
  return false;
#endif
}

/// True when the CPU and the OS run code built with -march=x86-64-v4.
[[nodiscard]] inline bool cpu_has_x86_64_v4() noexcept {
#if (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__)
  __builtin_cpu_init();
#if defined(__clang__)
  return cpu_has_x86_64_v3() && __builtin_cpu_supports("avx512f") &&
         __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq") &&
         __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl");
#else
  return __builtin_cpu_supports("x86-64-v4") != 0;
#endif
#else
  return false;
#endif
}

/// An instruction set of cmake/BalcalIsa.cmake and the CPU test it needs.
struct IsaCpuTest {
  std::string_view name;    ///< the set's name (what --isa takes)
  bool (*runs)() noexcept;  ///< true when this CPU and its OS run the set's code
};

/// The sets not every CPU runs, with their tests (the others, e.g. sse2 and scalar, run on every
/// CPU the build targets). One line per set of cmake/BalcalIsa.cmake that has CPUINFO flags.
inline constexpr IsaCpuTest isa_cpu_tests[] = {
    {"avx512", cpu_has_x86_64_v4},
    {"avx2", cpu_has_x86_64_v3},
};

}  // namespace balcal::app
