#pragma once
// grainflow plugin SDK: interface of a gas-grain drag law (plugin kind "drag").
// The air coupling (issue "air") uses it; no drag model acts in a vacuum run.

namespace grainflow {

/// Local state of the gas and the grains at one point.
struct DragState {
  double slip_speed_m_per_s = 0;        ///< |u - u_p|, air relative to grains
  double void_fraction = 1;             ///< Phi = 1 - rho_b/rho_p
  double gas_pressure_Pa = 101325;
  double gas_density_kg_per_m3 = 1.2;
  double gas_viscosity_Pa_s = 1.81e-5;
  double particle_diameter_m = 2e-4;
};

class DragLaw {
 public:
  virtual ~DragLaw() = default;
  /// Momentum exchange coefficient beta [kg/(m^3 s)]: the force per unit volume of the
  /// mixture on the grains is S_p = beta (u - u_p), and -S_p on the air.
  virtual double exchange_coefficient_kg_per_m3_s(const DragState& state) const = 0;
};

}  // namespace grainflow
