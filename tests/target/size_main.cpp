/// \file size_main.cpp
/// One entry point of the firmware path alone in an image, for its flash, RAM and stack
/// (scripts/firmware-size, docs/firmware.md): compiled with BALCAL_FIRMWARE_SIZE_ENTRY set to
/// an Entry enumerator (attitude, mean, ...), or unset for the baseline image (startup and an
/// empty main), whose size the table subtracts. The reading comes from a volatile, so nothing is
/// computed at compile time; the correction is rebuilt from one stored correction (in flash,
/// reached through a volatile pointer, so that it is not folded into the code). With
/// BALCAL_FIRMWARE_SIZE_MAKE_CORRECTION the image rebuilds a correction and nothing else.

#include "firmware_cases_data.hpp"

namespace {

/// Stored correction k, reached at run time.
template <std::size_t k>
const balcal::firmware::StoredCorrection<float>& stored_at_run_time() noexcept {
  static constexpr balcal::firmware::StoredCorrection<float> stored =
      balcal::firmware::cases::stored[k];
  static const balcal::firmware::StoredCorrection<float>* volatile pointer = &stored;
  return *pointer;
}

}  // namespace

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
        stored_at_run_time<static_cast<std::size_t>(entry) - 1>());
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
#elif BALCAL_FIRMWARE_SIZE_MAKE_CORRECTION
namespace {
volatile float output;
}  // namespace

extern "C" int firmware_main() {
  const auto c = balcal::firmware::make_correction(stored_at_run_time<0>());
  output = c ? c->matrix()(0, 0) : 0.0f;
  return 0;
}
#else
extern "C" int firmware_main() { return 0; }
#endif
