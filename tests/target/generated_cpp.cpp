/// \file generated_cpp.cpp
/// `balcal calibrate --method LS --format cpp-data` compiled for the Cortex-M4F (tests/target/):
/// its first set's matrix, double in the header, rounded to float at compile time (no double
/// arithmetic in the image), as a stored correction for the firmware path.

#include BALCAL_TARGET_GENERATED_CPP

#include "firmware_path.hpp"

balcal::firmware::StoredCorrection<float> generated_cpp_correction() noexcept {
  static constexpr balcal::firmware::StoredCorrection<float> stored = [] {
    balcal::firmware::StoredCorrection<float> s;
    s.rule = balcal::CombineRule::least_squares;
    for (std::size_t r = 0; r < 3; ++r) {
      for (std::size_t c = 0; c < 3; ++c) {
        s.matrix[3 * r + c] = static_cast<float>(balcal_generated::set0::matrix[r][c]);
      }
    }
    return s;
  }();
  return stored;
}
