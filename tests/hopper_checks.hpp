#pragma once
// Checks shared by the hopper tests (3-D and 2-D): grains have left the hopper through the
// outlet and nowhere else, with the mass conserved to round-off.

#include "sph_solver.hpp"

#include <doctest/doctest.h>
#include <cmath>
#include <nlohmann/json.hpp>

namespace grainflow::test {

inline void check_discharge_through_outlet_only(const nlohmann::json& summary, const SphSolver& solver) {
  const nlohmann::json& h = summary["hopper"];
  const double m0 = solver.settings().particle_mass_kg;
  // Grains have left through the slit (the bottom layer falls 1.25 mm in 16 ms).
  CHECK(h["discharged_mass_kg"].get<double>() > 10 * m0);
  // Nowhere else: the hopper lost exactly what crossed the outlet plane inside the outlet.
  const double discharged = h["discharged_mass_kg"], lost = h["mass_conservation"]["hopper_loss_kg"];
  CHECK(std::abs(lost / discharged - 1) < 1e-12);
  const double total = h["mass_conservation"]["total_kg"];
  CHECK(std::abs(total / (m0 * double(solver.store().size())) - 1) < 1e-12);
  CHECK(summary["status"] == "done");
}

/// Every particle in the hopper's box (100 x 5 mm, z >= 0): none below the bin's floor or
/// through a side wall.
inline void check_particles_in_box(const SphSolver& solver) {
  const ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  for (std::size_t i = 0; i < store.size(); ++i) {
    const double x = store.component(f.position, 0)[i], y = store.component(f.position, 1)[i],
                 z = store.component(f.position, 2)[i];
    REQUIRE(x >= 0);
    REQUIRE(x <= 0.1);
    REQUIRE(y >= 0);
    REQUIRE(y <= 0.005);
    REQUIRE(z >= 0);
  }
}

}  // namespace grainflow::test
