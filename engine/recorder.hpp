#pragma once
// Turns the world's state into trajectory frames (particles in stable-id order, so a frame
// does not depend on the memory order) and writes them.
#include "trajectory.hpp"
#include "world.hpp"

namespace silo {

Frame capture(const World& world);

} // namespace silo
