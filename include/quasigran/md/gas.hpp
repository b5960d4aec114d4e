#pragma once
// Random non-overlapping assemblies (the starting point of protocol A).
#include "quasigran/core/state.hpp"

#include <cstdint>

namespace qg::md {

// n equal spheres of the given diameter placed at random, without overlap, in a cubic cell of the
// given solid fraction (random sequential addition: keep below ~0.35). Zero velocities, no contacts.
// Deterministic in `seed` (own uniform generator on top of mt19937_64).
State random_gas(std::size_t n, double solid_fraction, std::uint64_t seed, double diameter = 1e-3,
                 const Material& material = {});

}  // namespace qg::md
