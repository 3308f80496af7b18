#pragma once
/// \file firmware_cases.hpp
/// The fixed cases the firmware test runs on the Cortex-M4F (target_main.cpp) and on the host
/// (host_cases.cpp), the same code on both: every entry point of firmware_path.hpp on every
/// reading. Each result is one line of text, floats as IEEE-754 bit patterns:
///   R <entry> <reading> <Gx> <Gy> <Gz> <sector> <I_deg> <T_deg> <status>
/// (G the corrected vector, sector −1 for the combined matrix, status the AttitudeStatus value),
/// or `R <entry> -1 invalid` when the stored correction is refused.

#include <bit>
#include <cstdint>
#include <span>

#include "firmware_path.hpp"

namespace balcal::firmware {

/// The number of stored corrections: one per BALCAL_FIRMWARE_CORRECTIONS entry.
inline constexpr int correction_count = entry_count - 1;

/// A reading stored as the bit patterns of its three floats.
using ReadingBits = std::array<std::uint32_t, 3>;

[[nodiscard]] inline Vector3<float> reading_of(const ReadingBits& b) noexcept {
  return {std::bit_cast<float>(b[0]), std::bit_cast<float>(b[1]), std::bit_cast<float>(b[2])};
}

namespace detail {

template <Entry e, class Emit, class Invoke>
void run_on_readings(const Correction<float>& correction, std::span<const ReadingBits> readings,
                     Emit& emit, Invoke& invoke) {
  for (std::size_t i = 0; i < readings.size(); ++i) {
    const Vector3<float> m = reading_of(readings[i]);
    EntryResult<float> r;
    invoke(e, [&] { r = run_entry<e>(correction, m); });
    emit(e, static_cast<int>(i), r);
  }
}

}  // namespace detail

/// Calls f() directly: run_cases()'s default way of calling an entry point.
struct DirectCall {
  template <class F>
  void operator()(Entry, F&& f) const {
    f();
  }
};

/// Runs every entry point on every reading; emit(entry, reading index, EntryResult<float>) for
/// each result, emit_invalid(entry) for a stored correction make_correction() refuses.
/// `stored` holds the corrections in BALCAL_FIRMWARE_CORRECTIONS order. invoke(entry, f) makes
/// each call, f() (the target measures the stack there).
template <class Emit, class EmitInvalid, class Invoke = DirectCall>
void run_cases(std::span<const StoredCorrection<float>, correction_count> stored,
               std::span<const ReadingBits> readings, Emit&& emit, EmitInvalid&& emit_invalid,
               Invoke&& invoke = {}) {
  detail::run_on_readings<Entry::attitude>(Correction<float>{}, readings, emit, invoke);
  std::size_t index = 0;
#define BALCAL_FIRMWARE_RUN(name, design)                             \
  if (const auto c = make_correction(stored[index++])) {              \
    detail::run_on_readings<Entry::name>(*c, readings, emit, invoke); \
  } else {                                                            \
    emit_invalid(Entry::name);                                        \
  }
  BALCAL_FIRMWARE_CORRECTIONS(BALCAL_FIRMWARE_RUN)
#undef BALCAL_FIRMWARE_RUN
}

}  // namespace balcal::firmware
