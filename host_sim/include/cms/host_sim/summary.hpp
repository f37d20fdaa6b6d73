// The one-paragraph summary cms-host-sim prints at exit: what came over the bus,
// what the drives sent and dropped, and every fault with its node and cause.
#pragma once

#include "cms/hal/can/can_bus.hpp"
#include "cms/host_sim/sim_robot.hpp"

#include <string>

namespace cms::host_sim {

//! Ends with a newline. `bus` is the backend's counters (frames, error frames, bus-off).
std::string summary_text(const SimRobot& robot, const hal::CanBusStats& bus);

}  // namespace cms::host_sim
