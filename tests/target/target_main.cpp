/// \file target_main.cpp
/// The firmware test program for the Cortex-M4F under QEMU (docs/firmware.md): every entry
/// point of firmware_path.hpp on the fixed cases (firmware_cases_data.hpp, written by
/// firmware_host_cases), one line per result over semihosting, then the generated firmware
/// headers' appliers (generated_applier.h) on the same readings (those over temperature at every
/// solve_temperatures_c), the deepest stack each entry point used (painted and scanned), then
/// END. The host compares the lines with its own
/// (host_cases.cpp, compare).

#include <cstdint>
#include <utility>

#include "firmware_cases_data.hpp"
#include "generated_applier.h"
#include "semihosting.hpp"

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
      .integer(r.passes)
      .space()
      .integer(r.range)
      .space()
      .integer(r.temperature_range)
      .space()
      .integer(r.converged ? 1 : 0)
      .space()
      .integer(static_cast<int>(r.attitude.status))
      .write();
}

void emit_generated(const char* format, int i, const balcal_generated_result& r) {
  Line()
      .text("G ")
      .text(format)
      .space()
      .integer(i)
      .space()
      .bits(r.corrected[0])
      .space()
      .bits(r.corrected[1])
      .space()
      .bits(r.corrected[2])
      .text(" -1 ")
      .bits(r.inclination_deg)
      .space()
      .bits(r.toolface_deg)
      .space()
      .integer(r.passes)
      .space()
      .integer(r.range)
      .space()
      .integer(r.temperature_range)
      .space()
      .integer(r.converged)
      .space()
      .integer(r.status)
      .write();
}

/// One line `STACK <name> <bytes>`: the deepest stack of an entry point.
void write_stack(const char* name, int bytes) {
  Line().text("STACK ").text(name).space().integer(bytes).write();
}

/// The deepest stack of `f` over every reading, bytes.
template <class F>
int deepest_stack_over_readings(F&& f) {
  int deepest = 0;
  for (const auto& bits : balcal::firmware::cases::readings) {
    const balcal::Vector3<float> m = balcal::firmware::reading_of(bits);
    auto call = [&] { f(m); };
    const int bytes = stack_bytes_of(call);
    if (bytes > deepest) deepest = bytes;
  }
  return deepest;
}

}  // namespace

extern "C" int firmware_main() {
  namespace cases = balcal::firmware::cases;
  balcal::firmware::run_cases(
      std::span<const balcal::firmware::StoredCorrection<float>,
                balcal::firmware::correction_count>(cases::stored),
      std::span<const balcal::firmware::StoredTable, balcal::firmware::table_count>(cases::tables),
      std::span<const balcal::firmware::StoredTemperatureTable,
                balcal::firmware::temperature_table_count>(cases::temperature_tables),
      cases::readings, emit,
      [](Entry e) { Line().text("R ").integer(static_cast<int>(e)).text(" -1 invalid").write(); },
      MeasuredCall{});
  balcal::firmware::run_generated_cases(cases::readings, emit_generated);
  // Rebuilding a correction from its stored matrices (correction_from_matrices), on its own.
  int rebuild_stack = 0;
  for (const auto& stored : cases::stored) {
    auto rebuild = [&] {
      volatile bool made = balcal::firmware::correction_of(stored).ok();
      (void)made;
    };
    const int bytes = stack_bytes_of(rebuild);
    if (bytes > rebuild_stack) rebuild_stack = bytes;
  }
  write_stack("correction_from_matrices", rebuild_stack);
  for (int e = 0; e < balcal::firmware::entry_count; ++e) {
    write_stack(balcal::firmware::entry_names[e], deepest_stack[static_cast<std::size_t>(e)]);
  }
  // The generated headers' solve() alone; those over temperature at every temperature of the
  // cases.
  float inclination = 0;
  float toolface = 0;
  int status = 0;
  using Solve = void (*)(const float*, float*, float*, int*);
  using TemperatureSolve = void (*)(const float*, float, float*, float*, int*);
  for (const auto& [name, solve] :
       {std::pair<const char*, Solve>{"generated_cpp", balcal_generated_cpp_solve},
        {"generated_c", balcal_generated_c_solve}}) {
    write_stack(name, deepest_stack_over_readings([&](const balcal::Vector3<float>& m) {
                  solve(m.data(), &inclination, &toolface, &status);
                }));
  }
  for (const auto& [name, solve] :
       {std::pair<const char*, TemperatureSolve>{"generated_temperature_cpp",
                                                 balcal_generated_temperature_cpp_solve},
        {"generated_temperature_c", balcal_generated_temperature_c_solve}}) {
    write_stack(name, deepest_stack_over_readings([&](const balcal::Vector3<float>& m) {
                  for (const float t : balcal::firmware::solve_temperatures_c) {
                    solve(m.data(), t, &inclination, &toolface, &status);
                  }
                }));
  }
  Line().text("END").write();
  return 0;
}
