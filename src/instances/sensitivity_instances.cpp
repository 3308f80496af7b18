// linearize_design(), instantiated once for balcal's own targets, as calibrate() is in
// calibrate_instances.cpp (see there). It calls calibrate(), which it takes from there too.
#define BALCAL_EXTERN_TEMPLATES
#include "balcal/error_model.hpp"

namespace balcal {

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
