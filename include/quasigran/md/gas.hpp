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

// Renumbers the grains in slab order (bins of about one mean diameter: z, then y, then x; the
// stored order within a bin), the contacts with them (i < j kept, listed in (i, j) order).
// Nothing physical changes. A packing compressed from random_gas's ordered gas has moved its
// grains by diameters: its index order is only roughly spatial, and in a 2-thread MD run the
// pairs that read the other thread's grains spread over many more pair blocks (15 of 36 instead
// of ~8 on the 4000-grain benchmark packing), which leaves less work to overlap with the wait.
void number_grains_by_position(State& s);

}  // namespace qg::md
