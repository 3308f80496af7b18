#pragma once
/// \file isa_dispatch.hpp
/// The run-time choice among the instruction sets of this build, for every table of per-set
/// kernels: the app's batch solvers (batch_solver.hpp) and session kernels (session_dispatch.hpp),
/// bench_solve's memory-only kernels (bench/memory_kernels.hpp). The sets come from
/// cmake/BalcalIsa.cmake (BALCAL_ISA_SETS, generated into isa_sets.hpp, widest first); whether this
/// CPU runs one from isa_cpu_tests (cpu_features.hpp). Each table's per-set units are generated
/// from one template (balcal_isa_units()); its accessors are named <prefix>_<set>, so a table is
/// `{BALCAL_ISA_SETS(X)}` with X(name) giving &<prefix>_##name() (batch_solver.cpp).
///
/// Use it only from code built with the baseline flags: it runs before any CPU check, and an
/// object built for a wider set must not emit its inline functions (batch_solver.hpp,
/// "One-definition rule").

#include <array>
#include <cstddef>
#include <iterator>
#include <span>
#include <string>
#include <string_view>

#include "cpu_features.hpp"
#include "isa_sets.hpp"

namespace balcal::app {

#define BALCAL_ISA_NAME_STRING_(name) #name,
/// The names of every set this build has, runnable here or not, widest first (what --isa takes,
/// besides "auto"); the last is "scalar".
inline constexpr std::string_view built_isa_sets[] = {BALCAL_ISA_SETS(BALCAL_ISA_NAME_STRING_)};
#undef BALCAL_ISA_NAME_STRING_
inline constexpr std::size_t built_isa_set_count = std::size(built_isa_sets);

/// True when this CPU runs set `name` (isa_cpu_tests; a set not listed there runs everywhere).
[[nodiscard]] inline bool cpu_runs_isa(std::string_view name) noexcept {
  for (const IsaCpuTest& t : isa_cpu_tests) {
    if (t.name == name) return t.runs();
  }
  return true;
}

/// "a, b, c".
template <class Names>
[[nodiscard]] std::string join_isa_names(const Names& names) {
  std::string text;
  for (std::string_view n : names) {
    if (!text.empty()) text += ", ";
    text += n;
  }
  return text;
}

/// One kernel table T per built set and the choice among those this CPU runs.
template <class T>
class IsaDispatch {
 public:
  /// table[i]: set built_isa_sets[i]'s kernels.
  explicit IsaDispatch(const std::array<const T*, built_isa_set_count>& table) noexcept {
    for (std::size_t i = 0; i < built_isa_set_count; ++i) {
      if (!cpu_runs_isa(built_isa_sets[i])) continue;
      names_[count_] = built_isa_sets[i];
      sets_[count_++] = table[i];
    }
  }

  /// The sets this CPU runs, widest first (the scalar fallback always last).
  [[nodiscard]] std::span<const T* const> available() const noexcept {
    return {sets_.data(), count_};
  }

  /// The widest set this CPU runs.
  [[nodiscard]] const T& widest() const noexcept { return *sets_[0]; }

  /// The set called `name`, or the widest for "auto"; nullptr when the name is unknown or this
  /// CPU cannot run that set.
  [[nodiscard]] const T* find(std::string_view name) const noexcept {
    if (name == "auto") return &widest();
    for (std::size_t i = 0; i < count_; ++i) {
      if (names_[i] == name) return sets_[i];
    }
    return nullptr;
  }

  /// Why find(name) refused `name`, e.g. "this CPU cannot run 'avx512' (it runs: auto, avx2,
  /// sse2, scalar)" or "unknown instruction set 'x' (it runs: ...)".
  [[nodiscard]] std::string refusal(std::string_view name) const {
    bool built = false;
    for (std::string_view n : built_isa_sets) built = built || n == name;
    return (built ? "this CPU cannot run '" : "unknown instruction set '") + std::string(name) +
           "' (it runs: auto, " + join_isa_names(std::span(names_.data(), count_)) + ")";
  }

 private:
  std::array<const T*, built_isa_set_count> sets_{};
  std::array<std::string_view, built_isa_set_count> names_{};
  std::size_t count_ = 0;
};

}  // namespace balcal::app
