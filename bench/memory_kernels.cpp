// Run-time choice of the memory-only kernels (memory_kernels.hpp), compiled with the baseline
// flags.
#include "memory_kernels.hpp"

namespace balcal_bench {

// The per-set accessors (memory_kernels_<isa>.cpp, generated from memory_kernels.cpp.in), for this
// table only.
#define BALCAL_ISA_DECLARE_(isa) const MemoryKernels& memory_kernels_##isa();
BALCAL_ISA_SETS(BALCAL_ISA_DECLARE_)
#undef BALCAL_ISA_DECLARE_

const balcal::app::IsaDispatch<MemoryKernels>& memory_kernel_sets() {
#define BALCAL_ISA_ENTRY_(isa) &memory_kernels_##isa(),
  static const balcal::app::IsaDispatch<MemoryKernels> d({BALCAL_ISA_SETS(BALCAL_ISA_ENTRY_)});
#undef BALCAL_ISA_ENTRY_
  return d;
}

}  // namespace balcal_bench
