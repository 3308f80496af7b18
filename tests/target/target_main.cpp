/// \file target_main.cpp
/// The firmware test program for the Cortex-M4F under QEMU (docs/firmware.md): every entry
/// point of firmware_path.hpp on the fixed cases (firmware_cases_data.hpp, written by
/// firmware_host_cases), one line per result over semihosting, the deepest stack each entry
/// point used (painted and scanned), the generated firmware headers' correction on the same
/// readings, then END. The host compares the lines with its own (host_cases.cpp, compare).

#include <cstdint>

#include "firmware_cases_data.hpp"
#include "semihosting.hpp"

#ifdef BALCAL_TARGET_GENERATED_CPP
balcal::firmware::StoredCorrection<float> generated_cpp_correction() noexcept;
#endif

namespace {

using balcal::firmware::Entry;
using balcal::firmware::EntryResult;
using balcal::target::Line;

constexpr std::uint32_t paint = 0xdeadbeefu;
constexpr int paint_words = 8192;  // 32 KiB below the caller's frame

/// Calls f() on a painted stack and returns how many bytes below the caller's stack pointer
/// it wrote: the deepest stack of the call, libm included.
template <class F>
[[gnu::noinline]] int stack_bytes_of(F& f) noexcept {
  std::uint32_t* sp = nullptr;
  asm volatile("mov %0, sp" : "=r"(sp));
  volatile std::uint32_t* const bottom = sp - paint_words;
  for (int i = 0; i < paint_words; ++i) bottom[i] = paint;
  f();
  int untouched = 0;
  while (untouched < paint_words && bottom[untouched] == paint) ++untouched;
  return 4 * (paint_words - untouched);
}

std::array<int, balcal::firmware::entry_count> deepest_stack{};

struct MeasuredCall {
  template <class F>
  void operator()(Entry e, F&& f) const {
    const int bytes = stack_bytes_of(f);
    int& deepest = deepest_stack[static_cast<std::size_t>(e)];
    if (bytes > deepest) deepest = bytes;
  }
};

void emit(Entry e, int i, const EntryResult<float>& r) {
  Line()
      .text("R ")
      .integer(static_cast<int>(e))
      .space()
      .integer(i)
      .space()
      .bits(r.corrected.x())
      .space()
      .bits(r.corrected.y())
      .space()
      .bits(r.corrected.z())
      .space()
      .integer(r.sector)
      .space()
      .bits(r.attitude.inclination_deg)
      .space()
      .bits(r.attitude.toolface_deg)
      .space()
      .integer(static_cast<int>(r.attitude.status))
      .write();
}

}  // namespace

extern "C" int firmware_main() {
  namespace cases = balcal::firmware::cases;
  balcal::firmware::run_cases(
      std::span<const balcal::firmware::StoredCorrection<float>,
                balcal::firmware::correction_count>(cases::stored),
      cases::readings, emit,
      [](Entry e) { Line().text("R ").integer(static_cast<int>(e)).text(" -1 invalid").write(); },
      MeasuredCall{});
  // Rebuilding a correction from its stored matrices, on its own.
  int make_correction_stack = 0;
  for (const auto& stored : cases::stored) {
    auto rebuild = [&] {
      volatile bool made = balcal::firmware::make_correction(stored).has_value();
      (void)made;
    };
    const int bytes = stack_bytes_of(rebuild);
    if (bytes > make_correction_stack) make_correction_stack = bytes;
  }
  Line().text("STACK make_correction ").integer(make_correction_stack).write();
  for (int e = 0; e < balcal::firmware::entry_count; ++e) {
    Line()
        .text("STACK ")
        .text(balcal::firmware::entry_names[e])
        .space()
        .integer(deepest_stack[static_cast<std::size_t>(e)])
        .write();
  }
  bool ok = true;
#ifdef BALCAL_TARGET_GENERATED_CPP
  // The matrices of `balcal calibrate --format cpp-data`, rounded to float at compile time, on the
  // same readings: each must give a finite inclination.
  const auto generated = balcal::firmware::make_correction(generated_cpp_correction());
  ok = generated.has_value();
  int solved = 0;
  for (const auto& bits : cases::readings) {
    const auto r = balcal::firmware::run_entry<Entry::least_squares>(
        *generated, balcal::firmware::reading_of(bits));
    solved += r.attitude.inclination_valid() ? 1 : 0;
  }
  Line().text("GENERATED cpp ").integer(solved).text(" readings solved").write();
#endif
#ifdef BALCAL_TARGET_GENERATED_C
  Line().text("GENERATED c compiled (C99)").write();
#endif
  Line().text("END").write();
  return ok ? 0 : 1;
}
