#pragma once
// Replicates by seed (case keys run.seed and run.perturbation; docs/model.md, "Replicates"):
// a seed other than 0 perturbs the initial state reproducibly. The numbers come from a
// counter-based generator keyed by (seed, what is perturbed, particle, axis), so that a seed
// gives the same bits on any thread count and whatever else the run draws.

#include <grainflow/boundary.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace grainflow {

/// Moves each lattice point along each axis by up to `amplitude_m`, uniformly at random, keyed
/// by its particle's index in the bed (`first_particle` for positions[0]: a rank's share);
/// in 2-D only in the plane x-z. Seed 0 leaves the lattice as it is.
void jitter_lattice(std::vector<Eigen::Vector3d>& positions, std::uint64_t seed, double amplitude_m, int dimensions,
                    std::size_t first_particle = 0);

/// Adds to each particle's velocity up to `amplitude_m_per_s` along each axis, uniformly at
/// random, keyed by the particle's place in the store, or with `particle_ids` by its id (on
/// many ranks, where the places are each rank's); in 2-D only in the plane x-z. Seed 0
/// leaves the velocities as they are.
void perturb_velocities(const ParticleView& particles, std::uint64_t seed, double amplitude_m_per_s, int dimensions,
                        const double* particle_ids = nullptr);

}  // namespace grainflow
