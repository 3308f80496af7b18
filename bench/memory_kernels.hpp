#pragma once
/// \file memory_kernels.hpp
/// bench_solve's memory-only kernels: they move the bytes of a batch solve (read x, y, z; write
/// two values, and a status when asked) with almost no arithmetic, the limit a solve is compared
/// with. They are compiled once per instruction set of cmake/BalcalIsa.cmake
/// (memory_kernels_<isa>.cpp, generated from memory_kernels.cpp.in), like the app's batch solver
/// (src/isa/batch_solver.hpp) whose kernels bench_solve times: the compiler vectorises their loops
/// with the unit's set and the streaming copy stores vectors of the set's width, so a solve and
/// its limit are always of one set. The app's dispatcher (src/isa/isa_dispatch.hpp) chooses.
///
/// One-definition rule: every function of the per-set units is of internal linkage or in
/// batch.hpp's per-ISA namespace, so they emit no inline function another object could share.

#include <cstddef>

#include "balcal/attitude.hpp"
#include "isa/isa_dispatch.hpp"

namespace balcal_bench {

/// Reads x, y, z, writes two values (and a status when st != null).
template <class S>
using CopyFn = void (*)(const S* x, const S* y, const S* z, S* a, S* b, balcal::AttitudeStatus* st,
                        std::size_t n);
/// As CopyFn from interleaved xyz.
template <class S>
using CopyAosFn = void (*)(const S* xyz, S* a, S* b, balcal::AttitudeStatus* st, std::size_t n);

/// The memory-only kernels of one instruction set.
struct MemoryKernels {
  const char* name = nullptr;  ///< the set's name in cmake/BalcalIsa.cmake
  CopyFn<double> copy_d = nullptr;
  CopyAosFn<double> copy_aos_d = nullptr;
  CopyFn<float> copy_f = nullptr;
  CopyFn<double> copy_nt_d = nullptr;  ///< copy with streaming stores
  CopyFn<float> copy_nt_f = nullptr;
  CopyAosFn<float> copy_aos_f = nullptr;

  [[nodiscard]] CopyFn<double> copy(double) const { return copy_d; }
  [[nodiscard]] CopyFn<float> copy(float) const { return copy_f; }
  [[nodiscard]] CopyFn<double> copy_nt(double) const { return copy_nt_d; }
  [[nodiscard]] CopyFn<float> copy_nt(float) const { return copy_nt_f; }
  [[nodiscard]] CopyAosFn<double> copy_aos(double) const { return copy_aos_d; }
  [[nodiscard]] CopyAosFn<float> copy_aos(float) const { return copy_aos_f; }
};

/// The memory-only kernels of every set this build has and the run-time choice among them.
const balcal::app::IsaDispatch<MemoryKernels>& memory_kernel_sets();

}  // namespace balcal_bench
