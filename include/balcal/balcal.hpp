#pragma once
/// \file balcal.hpp
/// Umbrella header: everything in the balcal core.

#include "balcal/angles.hpp"
#include "balcal/attitude.hpp"
#include "balcal/correction.hpp"
#include "balcal/correction_table.hpp"
#include "balcal/design.hpp"
#include "balcal/sensor.hpp"
#include "balcal/stats.hpp"
#include "balcal/temperature_table.hpp"
#include "balcal/types.hpp"
#include "balcal/version.hpp"
