// MJCF for the hull, generated from the plant config: one free body at the CG (inertia from
// the vehicle file, not from geoms), an ellipsoid hull geom of the vehicle's length and
// diameter, sites at the centre of buoyancy and at each thruster. World frame is NED: gravity
// points along +z. The hull collides only with the seabed plane (MuJoCo's soft contact, with the
// scenario's friction); MuJoCo's fluid model is off (density 0) because the plant applies its own
// hydrodynamics.
#pragma once

#include <string>

#include "hull/vehicle_config.hpp"

namespace auvsim {

std::string hullMjcf(const PlantConfig& cfg);

}  // namespace auvsim
