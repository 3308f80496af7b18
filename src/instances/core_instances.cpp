// The core's heaviest templates, instantiated once for balcal's own targets (tests, app,
// benchmarks), which see them as `extern template` (BALCAL_EXTERN_TEMPLATES, set by the CMake
// target balcal_core_instances). Instantiating calibrate() and linearize_design() — Eigen's SVD,
// LU and Householder QR inside — costs several seconds of compile time per scalar type; without
// this every test file paid it again. Users of the header-only library are not affected.
#include "balcal/correction.hpp"
#include "balcal/error_model.hpp"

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

template SensitivityResult<float> linearize_design(const Design<float>&,
                                                   std::span<const Vector3<float>>,
                                                   const CalibrationLimits<float>&) noexcept;
template SensitivityResult<double> linearize_design(const Design<double>&,
                                                    std::span<const Vector3<double>>,
                                                    const CalibrationLimits<double>&) noexcept;
template SensitivityResult<float> linearize_design(const Design<float>&,
                                                   const AffineSensorModel<float>&,
                                                   const CalibrationLimits<float>&) noexcept;
template SensitivityResult<double> linearize_design(const Design<double>&,
                                                    const AffineSensorModel<double>&,
                                                    const CalibrationLimits<double>&) noexcept;

}  // namespace balcal
