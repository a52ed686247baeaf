#include "viscosity_estimate.hpp"

#include "sph_settings.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace grainflow {

ArtificialViscosityEstimate estimate_artificial_viscosity(const SphSolver& solver, double bed_height_m,
                                                          double particle_diameter_m) {
  const SphSettings& s = solver.settings();
  const ParticleStore& store = solver.store();
  const double* c = store.component(solver.fields().wave_speed, 0);
  std::vector<double> wave(c, c + store.size());
  double median_c = 0;
  if (!wave.empty()) {
    std::nth_element(wave.begin(), wave.begin() + std::ptrdiff_t(wave.size() / 2), wave.end());
    median_c = wave[wave.size() / 2];
  }
  ArtificialViscosityEstimate e;
  // Monaghan's term is a shear viscosity of about alpha h c / 8 (Monaghan, Rep. Prog. Phys.
  // 68, 2005, section 4; 1/10 in place of 1/8 in 3-D), with h the bed's.
  e.kinematic_viscosity_m2_per_s = s.artificial_viscosity_alpha * s.bed_smoothing_length_m() * median_c / 8;
  const double rho_b = solver.store().size() > 0 ? store.component(solver.fields().bulk_density, 0)[0] : 0;
  e.pressure_Pa = rho_b * s.gravity_m_per_s2.norm() * bed_height_m / 2;
  const double friction_stress_Pa = 0.5 * e.pressure_Pa;
  if (e.kinematic_viscosity_m2_per_s > 0 && rho_b > 0 && e.pressure_Pa > 0) {
    e.strain_rate_per_s = 0.1 * friction_stress_Pa / (rho_b * e.kinematic_viscosity_m2_per_s);
    e.inertial_number =
        e.strain_rate_per_s * particle_diameter_m / std::sqrt(e.pressure_Pa / s.particle_density_kg_per_m3);
  }
  e.dominates_dense_flow = s.stabilisation == Stabilisation::monaghan && e.kinematic_viscosity_m2_per_s > 0 &&
                           e.inertial_number < 0.1;
  e.text = fmt::format(
      "artificial viscosity ({}): Monaghan's term is a shear viscosity of about alpha h c / 8 = {:.3g} m^2/s "
      "(alpha {}, h {:.3g} m, median wave speed {:.3g} m/s); at half the bed's height (p = {:.3g} Pa) its shear "
      "stress is a tenth of a friction of 0.5 p at a strain rate of {:.3g} /s, inertial number {:.2g}",
      stabilisation_name(s.stabilisation), e.kinematic_viscosity_m2_per_s, s.artificial_viscosity_alpha,
      s.bed_smoothing_length_m(), median_c, e.pressure_Pa, e.strain_rate_per_s, e.inertial_number);
  if (e.dominates_dense_flow)
    e.text += fmt::format(
        ". Dense flows shear at inertial numbers up to 0.1: wherever this case's grains shear faster than {:.3g} /s "
        "the method, not the law, sets part of their speed (on the incline, docs/validation.md, it sets most of "
        "it). sph.stabilisation=balsara takes the term off shear",
        e.strain_rate_per_s);
  else if (s.stabilisation != Stabilisation::monaghan)
    e.text += "; the stabilisation keeps the term off smooth shear";
  return e;
}

}  // namespace grainflow
