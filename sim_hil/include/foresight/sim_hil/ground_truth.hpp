// Ground-truth observation of the reference world as the planner's planar world (the observation
// source used until perception plugs in).
#pragma once

#include "foresight/models/world_state.hpp"
#include "foresight/sim_hil/reference_world.hpp"

namespace foresight::sim_hil {

// Every object's footprint (projected from its current 3-D orientation), height and SE(2) pose;
// objects resting on another (bottom more than 5 mm above the table) name their support.
// Footprints and heights are those the world collides with: grown by its collision margin.
models::PlanarWorld ObservePlanar(const ReferenceWorld& world);

// The same for a scene file's start poses, without simulating.
models::PlanarWorld PlanarFromScenario(const Scenario& scenario, const models::Workspace& workspace = {},
                                       double collision_margin_m = 0.0);

}  // namespace foresight::sim_hil
