/// \file size_main.cpp
/// One entry point of the firmware path alone in an image, for its flash, RAM and stack
/// (scripts/firmware-size, docs/firmware.md): compiled with BALCAL_FIRMWARE_SIZE_ENTRY set to
/// an Entry enumerator (attitude, mean, ..., table_blend, temperature_table_blend, ...),
/// BALCAL_FIRMWARE_SIZE_REBUILD (a correction rebuilt from stored matrices and nothing else),
/// BALCAL_FIRMWARE_SIZE_GENERATED_CPP or _C (a generated firmware header's solve(), with
/// generated_cpp.cpp or generated_c.c), BALCAL_FIRMWARE_SIZE_GENERATED_TEMPERATURE_CPP or _C (a
/// generated header over temperature's solve(m, temperature_c), with
/// generated_temperature_cpp.cpp or generated_temperature_c.c), or none of them for the baseline
/// image (startup and an empty main), whose size the table subtracts. The reading (and the
/// temperature) comes from a volatile, so nothing is computed at compile time; the correction (the
/// table) is rebuilt from stored matrices in flash, reached through a volatile pointer so that they
/// are not folded into the code, into static storage, as a firmware keeps it (its RAM counts).

#include "firmware_cases_data.hpp"
#include "generated_applier.h"

namespace {

/// `value` reached at run time.
template <class T>
const T& at_run_time(const T& value) noexcept {
  static const T* volatile pointer = &value;
  return *pointer;
}

[[maybe_unused]] volatile float input[3] = {0.01f, 0.02f, 5.0f};
[[maybe_unused]] volatile float temperature_c = 60.0f;
[[maybe_unused]] volatile float output[3];
[[maybe_unused]] volatile int status;

}  // namespace

#ifdef BALCAL_FIRMWARE_SIZE_ENTRY
namespace {

using balcal::firmware::Entry;

/// Static storage of a T, in the image only when the entry point uses it (a variable template
/// is instantiated where it is used).
template <class T>
T static_storage;

/// Entry point e alone (a template, so that the branches of the other kinds are discarded).
template <Entry entry>
int run_size_entry() {
  constexpr int entry_index = static_cast<int>(entry);
  const float x = input[0];
  const float y = input[1];
  const float z = input[2];
  const balcal::Vector3<float> m(x, y, z);
  if constexpr (balcal::firmware::is_temperature_table(entry)) {
    auto& table = static_storage<balcal::firmware::FirmwareTemperatureTable>;
    static constexpr balcal::firmware::StoredTemperatureTable stored =
        balcal::firmware::cases::temperature_tables[entry_index - 1 -
                                                    balcal::firmware::correction_count -
                                                    balcal::firmware::table_count];
    if (!balcal::firmware::make_temperature_table<float>(at_run_time(stored), table)) return 1;
    const auto r = balcal::firmware::run_temperature_table_entry<entry>(table, m, temperature_c);
    output[0] = r.inclination_deg;
    output[1] = r.toolface_deg;
    output[2] = r.temperature_used_c;
    status = static_cast<int>(r.status);
  } else if constexpr (balcal::firmware::is_table(entry)) {
    auto& table = static_storage<balcal::CorrectionTable<float, balcal::firmware::table_set_count>>;
    static constexpr balcal::firmware::StoredTable stored =
        balcal::firmware::cases::tables[entry_index - 1 - balcal::firmware::correction_count];
    if (!balcal::firmware::make_table<float>(at_run_time(stored), table)) return 1;
    const auto r = balcal::firmware::run_table_entry<entry>(table, m);
    output[0] = r.inclination_deg;
    output[1] = r.toolface_deg;
    output[2] = r.interpolated_at_deg;
    status = static_cast<int>(r.status);
  } else {
    const auto run = [&](const balcal::Correction<float>& correction) {
      const auto r = balcal::firmware::run_entry<entry>(correction, m);
      output[0] = r.attitude.inclination_deg;
      output[1] = r.attitude.toolface_deg;
      output[2] = r.corrected.z();
      status = static_cast<int>(r.attitude.status);
    };
    if constexpr (entry == Entry::attitude) {
      run(balcal::Correction<float>{});  // not read: the attitude of M itself
    } else {
      auto& correction = static_storage<balcal::Correction<float>>;
      static constexpr balcal::firmware::StoredCorrection<float> stored =
          balcal::firmware::cases::stored[entry_index - 1];
      const balcal::CalibrationResult<float> c =
          balcal::firmware::correction_of(at_run_time(stored));
      if (!c.ok()) return 1;
      correction = *c.correction;
      run(correction);
    }
  }
  return 0;
}

}  // namespace

extern "C" int firmware_main() { return run_size_entry<Entry::BALCAL_FIRMWARE_SIZE_ENTRY>(); }
#elif BALCAL_FIRMWARE_SIZE_REBUILD
extern "C" int firmware_main() {
  static constexpr balcal::firmware::StoredCorrection<float> stored =
      balcal::firmware::cases::stored[0];
  const balcal::CalibrationResult<float> c = balcal::firmware::correction_of(at_run_time(stored));
  output[0] = c.ok() ? c.correction->matrix()(0, 0) : 0.0f;
  return 0;
}
#elif BALCAL_FIRMWARE_SIZE_GENERATED_CPP || BALCAL_FIRMWARE_SIZE_GENERATED_C || \
    BALCAL_FIRMWARE_SIZE_GENERATED_TEMPERATURE_CPP || BALCAL_FIRMWARE_SIZE_GENERATED_TEMPERATURE_C
extern "C" int firmware_main() {
  const float m[3] = {input[0], input[1], input[2]};
  float inclination = 0;
  float toolface = 0;
  int s = 0;
#if BALCAL_FIRMWARE_SIZE_GENERATED_CPP
  balcal_generated_cpp_solve(m, &inclination, &toolface, &s);
#elif BALCAL_FIRMWARE_SIZE_GENERATED_C
  balcal_generated_c_solve(m, &inclination, &toolface, &s);
#elif BALCAL_FIRMWARE_SIZE_GENERATED_TEMPERATURE_CPP
  balcal_generated_temperature_cpp_solve(m, temperature_c, &inclination, &toolface, &s);
#else
  balcal_generated_temperature_c_solve(m, temperature_c, &inclination, &toolface, &s);
#endif
  output[0] = inclination;
  output[1] = toolface;
  status = s;
  return 0;
}
#else
extern "C" int firmware_main() { return 0; }
#endif
