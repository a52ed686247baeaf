#pragma once
// How much of a dense flow's shear stress the artificial viscosity would carry (docs/model.md
// section 1, "Stabilisation"): printed by `grainflow check`, logged by `run`.

#include "sph_solver.hpp"

#include <string>

namespace grainflow {

struct ArtificialViscosityEstimate {
  double kinematic_viscosity_m2_per_s = 0;  ///< nu = alpha h c / 8, Monaghan's term in shear
  double pressure_Pa = 0;                   ///< p = rho_b |g| H / 2, at half the bed's height H
  /// The strain rate at which the term's shear stress rho_b nu gamma_dot is a tenth of a
  /// friction of 0.5 times p, and the inertial number gamma_dot d / sqrt(p / rho_p) there.
  double strain_rate_per_s = 0, inertial_number = 0;
  /// Whether the case's stabilisation applies the term to shear (Monaghan's) and dense flows
  /// (inertial numbers up to 0.1) shear faster than that rate.
  bool dominates_dense_flow = false;
  std::string text;  ///< the above in a sentence, with the advice where it dominates
};

/// From the solver's state after a first evaluation of the rates (its median wave speed),
/// the bed's height [m] and the grain diameter [m].
ArtificialViscosityEstimate estimate_artificial_viscosity(const SphSolver& solver, double bed_height_m,
                                                          double particle_diameter_m);

}  // namespace grainflow
