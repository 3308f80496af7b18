#pragma once
/// \file kernels.hpp
/// The batch kernels of every instruction set for the benchmarks, chosen at run time by the app's
/// dispatcher (src/isa/isa_dispatch.hpp).
///
/// include/balcal/batch.hpp compiles for the flags of the translation unit that includes it and
/// puts its functions in an inline namespace named after that instruction set. Here the same
/// source (kernels_impl.hpp) is compiled once per set of cmake/BalcalIsa.cmake, with that set's
/// flags (kernels_<isa>.cpp, generated from kernels.cpp.in), and best_kernels() picks the widest
/// one the CPU runs. One binary runs everywhere; no exported target gets any flag.
///
/// One-definition rule: inline functions outside balcal's batch namespace (Eigen, the scalar
/// solve, the standard library) are emitted by several of these translation units with
/// different flags. kernels.cpp (baseline flags, linked before the per-ISA objects) instantiates
/// the ones the kernels call, so the linker keeps baseline copies (bench/CMakeLists.txt).

#include <cstddef>
#include <span>
#include <string_view>

#include "balcal/attitude.hpp"
#include "balcal/batch.hpp"
#include "balcal/correction.hpp"

namespace balcal_bench {

template <class S>
using SoaFn = balcal::BatchCounts (*)(const balcal::Correction<S>*, balcal::VectorColumns<S>,
                                      balcal::AttitudeColumns<S>);
template <class S>
using AosFn = balcal::BatchCounts (*)(const balcal::Correction<S>*,
                                      std::span<const balcal::Vector3<S>>,
                                      balcal::AttitudeColumns<S>);
/// The memory-only kernel: reads x, y, z, writes two values (and a status when st != null).
template <class S>
using CopyFn = void (*)(const S* x, const S* y, const S* z, S* a, S* b, balcal::AttitudeStatus* st,
                        std::size_t n);
/// As CopyFn from interleaved xyz.
template <class S>
using CopyAosFn = void (*)(const S* xyz, S* a, S* b, balcal::AttitudeStatus* st, std::size_t n);

/// The kernels of one instruction set.
struct Kernels {
  const char* name = nullptr;  ///< the set's name in cmake/BalcalIsa.cmake
  const char* isa = nullptr;   ///< balcal::batch_isa() of that translation unit
  std::size_t width_double = 0;
  std::size_t width_float = 0;
  SoaFn<double> soa_d = nullptr;
  AosFn<double> aos_d = nullptr;
  SoaFn<float> soa_f = nullptr;
  AosFn<float> aos_f = nullptr;
  CopyFn<double> copy_d = nullptr;
  CopyAosFn<double> copy_aos_d = nullptr;
  CopyFn<float> copy_f = nullptr;
  CopyFn<double> copy_nt_d = nullptr;  ///< copy with streaming stores
  CopyFn<float> copy_nt_f = nullptr;
  CopyAosFn<float> copy_aos_f = nullptr;

  [[nodiscard]] SoaFn<double> soa(double) const { return soa_d; }
  [[nodiscard]] SoaFn<float> soa(float) const { return soa_f; }
  [[nodiscard]] AosFn<double> aos(double) const { return aos_d; }
  [[nodiscard]] AosFn<float> aos(float) const { return aos_f; }
  [[nodiscard]] CopyFn<double> copy(double) const { return copy_d; }
  [[nodiscard]] CopyFn<float> copy(float) const { return copy_f; }
  [[nodiscard]] CopyFn<double> copy_nt(double) const { return copy_nt_d; }
  [[nodiscard]] CopyFn<float> copy_nt(float) const { return copy_nt_f; }
  [[nodiscard]] CopyAosFn<double> copy_aos(double) const { return copy_aos_d; }
  [[nodiscard]] CopyAosFn<float> copy_aos(float) const { return copy_aos_f; }
};

/// Kernel sets this CPU can run, widest first.
std::span<const Kernels* const> available_kernels();

/// The widest kernel set this CPU runs; BALCAL_ISA=<a set's name> in the environment overrides
/// (when the CPU runs that set).
const Kernels& best_kernels();

}  // namespace balcal_bench
