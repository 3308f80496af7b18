#pragma once
/// \file isa_unit_check.hpp
/// Included by every generated per-set unit (balcal_isa_units(), cmake/BalcalIsa.cmake), which
/// defines BALCAL_ISA_KERNELS: the build fails when the unit's flags do not give the kernels its
/// set promises (balcal::batch_isa(), e.g. "avx2_fma": AVX2 and FMA, no AVX-512). Empty: the
/// architecture's baseline set, not checked.

#include <string_view>

#include "balcal/batch.hpp"

static_assert(std::string_view(BALCAL_ISA_KERNELS).empty() ||
                  std::string_view(balcal::batch_isa()) == BALCAL_ISA_KERNELS,
              "this unit's flags do not give the kernels of its instruction set "
              "(cmake/BalcalIsa.cmake)");
