#include "replicate.hpp"

namespace grainflow {

namespace {

/// SplitMix64's finaliser (Steele, Lea & Flood, OOPSLA 2014): a bijection of 64-bit words
/// whose outputs for consecutive inputs pass BigCrush.
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/// What a draw perturbs: each has numbers of its own.
enum class Stream : std::uint64_t { lattice = 1, velocity = 2 };

/// A number uniform in [-1, 1) for (seed, stream, particle, axis).
double uniform(std::uint64_t seed, Stream stream, std::uint64_t particle, int axis) {
  const std::uint64_t word = mix(mix(mix(mix(seed) ^ std::uint64_t(stream)) ^ particle) ^ std::uint64_t(axis));
  return double(word >> 11) * 0x1.0p-52 - 1.0;  // 53 bits: [0, 2) - 1
}

/// The axes a 2-D case moves along (the plane x-z), or all three.
bool moves_along(int axis, int dimensions) { return dimensions == 3 || axis != 1; }

}  // namespace

void jitter_lattice(std::vector<Eigen::Vector3d>& positions, std::uint64_t seed, double amplitude_m, int dimensions,
                    std::size_t first_particle) {
  if (seed == 0) return;
  for (std::size_t k = 0; k < positions.size(); ++k)
    for (int a = 0; a < 3; ++a)
      if (moves_along(a, dimensions))
        positions[k][a] += amplitude_m * uniform(seed, Stream::lattice, first_particle + k, a);
}

void perturb_velocities(const ParticleView& particles, std::uint64_t seed, double amplitude_m_per_s, int dimensions,
                        const double* particle_ids) {
  if (seed == 0) return;
  for (std::size_t i = 0; i < particles.count; ++i) {
    const std::uint64_t key = particle_ids ? std::uint64_t(particle_ids[i]) : i;
    for (int a = 0; a < 3; ++a)
      if (moves_along(a, dimensions))
        particles.velocity_m_per_s[a][i] += amplitude_m_per_s * uniform(seed, Stream::velocity, key, a);
  }
}

}  // namespace grainflow
