#pragma once
// Random non-overlapping assemblies (the starting point of protocol A).
#include "quasigran/core/size_distribution.hpp"
#include "quasigran/core/state.hpp"

#include <cstddef>
#include <cstdint>

namespace qg::md {

// The defaults of a random gas, the one place they live: study::GasOptions (`quasigran gas`,
// Python's gas), the compress scene's gas (study::SceneCompressSettings), random_gas's default
// diameter and protocol A's starting gas in md::PrepareSettings (sizes, gas_solid_fraction)
// read them. PrepareSettings keeps its own grains and seed (a sample's, not a gas's).
struct GasSettings {
  std::size_t grains = 500;
  double solid_fraction = 0.3;  // random sequential addition: keep below ~0.35
  std::uint64_t seed = 1;
  double diameter = 1e-3;       // equal spheres [m]
};

// n equal spheres of the given diameter placed at random, without overlap, in a cubic cell of the
// given solid fraction (random sequential addition: keep below ~0.35). Zero velocities, no contacts.
// Deterministic in `seed` (own uniform generator on top of mt19937_64).
State random_gas(std::size_t n, double solid_fraction, std::uint64_t seed,
                 double diameter = GasSettings{}.diameter, const Material& material = {});

// The same with diameters drawn from `sizes` (SizeDistribution::sample, placed largest first);
// the state records the distribution (State::size_distribution) unless it is monodisperse. A
// monodisperse distribution gives, bit for bit, the equal-sphere gas above.
State random_gas(std::size_t n, double solid_fraction, std::uint64_t seed, const SizeDistribution& sizes,
                 const Material& material = {});

}  // namespace qg::md
