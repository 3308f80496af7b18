#include "sim/session_kernels.hpp"

namespace balcal::app {

namespace {

balcal::SeriesStats<double> series_stats(const SeriesMoments& m) noexcept {
  return balcal::SeriesAccumulator<double>::from_state(static_cast<int>(m.count), m.mean, m.m2,
                                                       m.sum_squares, m.min, m.max)
      .result();
}

}  // namespace

balcal::ErrorStats<double> sweep_stats(const SweepMoments& m) noexcept {
  return {series_stats(m.inclination), series_stats(m.toolface), static_cast<int>(m.points),
          static_cast<int>(m.toolface_undefined), static_cast<int>(m.rejected)};
}

void detail::accumulate_sweeps_scalar_set(const SweepBlock& b) noexcept {
  for (std::size_t c = 0; c < b.cells; ++c) {
    balcal::ErrorAccumulator<double> acc;
    for (std::size_t t = 0; t < b.sweep; ++t) {
      const std::size_t at = b.first[c] + t;
      acc.add(b.inclination_ref_deg[c], b.toolface_ref_deg[t],
              {b.solved_inclination_deg[at], b.solved_toolface_deg[at], b.solved_status[at]});
    }
    b.out[c] = acc.result();
  }
}

}  // namespace balcal::app
