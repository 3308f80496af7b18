// calibrate(), instantiated once for balcal's own targets (tests, app, benchmarks, the fuzz
// build), which see it as `extern template` (BALCAL_EXTERN_TEMPLATES, set by the CMake target
// balcal_core_instances). Its instantiation — Eigen's SVD, LU and Householder QR inside — costs
// several seconds of compile time per scalar type; without this every test file paid it again.
// linearize_design() is in sensitivity_instances.cpp, so that the two compile in parallel. Users
// of the header-only library are not affected.
#include "balcal/correction.hpp"

namespace balcal {

template CalibrationResult<float> calibrate(const Design<float>&, std::span<const Vector3<float>>,
                                            const CalibrationLimits<float>&) noexcept;
template CalibrationResult<double> calibrate(const Design<double>&,
                                             std::span<const Vector3<double>>,
                                             const CalibrationLimits<double>&) noexcept;
template CalibrationResult<float> calibrate(const PreparedDesign<float>&,
                                            std::span<const Vector3<float>>,
                                            const CalibrationLimits<float>&) noexcept;
template CalibrationResult<double> calibrate(const PreparedDesign<double>&,
                                             std::span<const Vector3<double>>,
                                             const CalibrationLimits<double>&) noexcept;

}  // namespace balcal
