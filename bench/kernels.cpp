// Run-time choice of the batch kernels (kernels.hpp), compiled with the baseline flags.
#include "kernels.hpp"

#include <cstdlib>

#include "balcal/correction.hpp"
#include "batch_baseline_copies.hpp"  // the baseline copies: see that file
#include "isa_dispatch.hpp"

namespace balcal_bench {

// The per-set accessors (kernels_<isa>.cpp, generated from kernels.cpp.in), for this table only.
#define BALCAL_ISA_DECLARE_(isa) const Kernels& kernels_##isa();
BALCAL_ISA_SETS(BALCAL_ISA_DECLARE_)
#undef BALCAL_ISA_DECLARE_

namespace {

const balcal::app::IsaDispatch<Kernels>& dispatch() {
#define BALCAL_ISA_ENTRY_(isa) &kernels_##isa(),
  static const balcal::app::IsaDispatch<Kernels> d({BALCAL_ISA_SETS(BALCAL_ISA_ENTRY_)});
#undef BALCAL_ISA_ENTRY_
  return d;
}

}  // namespace

std::span<const Kernels* const> available_kernels() { return dispatch().available(); }

const Kernels& best_kernels() {
  static const Kernels* best = [] {
    const char* want = std::getenv("BALCAL_ISA");
    const Kernels* k = want != nullptr ? dispatch().find(want) : nullptr;
    return k != nullptr ? k : &dispatch().widest();
  }();
  return *best;
}

}  // namespace balcal_bench
