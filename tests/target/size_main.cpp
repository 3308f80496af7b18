/// \file size_main.cpp
/// One entry point of the firmware path alone in an image, for its flash, RAM and stack
/// (scripts/firmware-size, docs/firmware.md): compiled with BALCAL_FIRMWARE_SIZE_ENTRY set to
/// an Entry enumerator (attitude, mean, ...), or unset for the baseline image (startup and an
/// empty main), whose size the table subtracts. The reading comes from a volatile, so nothing is
/// computed at compile time; the correction is rebuilt from its stored matrices.

#include "firmware_cases_data.hpp"

#ifdef BALCAL_FIRMWARE_SIZE_ENTRY
namespace {

using balcal::firmware::Entry;

constexpr Entry entry = Entry::BALCAL_FIRMWARE_SIZE_ENTRY;

volatile float input[3] = {0.01f, 0.02f, 5.0f};
volatile float output[3];
volatile int status;

}  // namespace

extern "C" int firmware_main() {
  const float x = input[0];
  const float y = input[1];
  const float z = input[2];
  const balcal::Vector3<float> m(x, y, z);
  balcal::Correction<float> correction;
  if constexpr (entry != Entry::attitude) {
    const auto c = balcal::firmware::make_correction(
        balcal::firmware::cases::stored[static_cast<std::size_t>(entry) - 1]);
    if (!c) return 1;
    correction = *c;
  }
  const auto r = balcal::firmware::run_entry<entry>(correction, m);
  output[0] = r.attitude.inclination_deg;
  output[1] = r.attitude.toolface_deg;
  output[2] = r.corrected.z();
  status = static_cast<int>(r.attitude.status);
  return 0;
}
#else
extern "C" int firmware_main() { return 0; }
#endif
