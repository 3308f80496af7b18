#pragma once
/// \file batch_baseline_copies.hpp
/// Baseline copies of the inline functions outside batch.hpp's per-ISA namespace that the per-ISA
/// kernels call out of line. Included by exactly one translation unit per program, compiled with
/// the baseline flags and linked before the per-ISA objects (src/isa/batch_solver.cpp for the app,
/// bench/kernels.cpp for bench_solve), so the linker keeps these copies for the whole program
/// (batch_solver.hpp, "One-definition rule"). The test batch_solver_symbols fails when one is
/// missing here.

#include "balcal/attitude.hpp"
#include "balcal/batch.hpp"
#include "balcal/correction.hpp"

template balcal::AttitudeDeg<double> balcal::solve_attitude_deg<double>(
    const balcal::Vector3<double>&) noexcept;
template balcal::AttitudeDeg<float> balcal::solve_attitude_deg<float>(
    const balcal::Vector3<float>&) noexcept;
template balcal::AttitudeRad<double> balcal::detail::solve_attitude_unwrapped<double>(
    const balcal::Vector3<double>&) noexcept;
template balcal::AttitudeRad<float> balcal::detail::solve_attitude_unwrapped<float>(
    const balcal::Vector3<float>&) noexcept;
template class balcal::Correction<double>;
template class balcal::Correction<float>;

namespace balcal::detail {
namespace {
// BatchCounts::add is not a template: a kept pointer to it makes the including object emit it.
[[gnu::used]] void (BatchCounts::*const keep_batch_counts_add)(AttitudeStatus) noexcept =
    &BatchCounts::add;
}  // namespace
}  // namespace balcal::detail
