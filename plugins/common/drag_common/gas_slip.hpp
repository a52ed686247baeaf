#pragma once
// The Cunningham slip factor of a grain in a gas (model-notes section 3, paper section 5.2),
// with Davies' constants: Cc = 1 + Kn (1.257 + 0.4 exp(-1.1/Kn)), Kn = 2 lambda / Dp, and the
// mean free path lambda = lambda_1atm (101325 Pa / P). Shared by the drag plugins.

#include <cmath>

namespace grainflow::drag {

inline double cunningham_slip_factor(double pressure_Pa, double particle_diameter_m, double mean_free_path_1atm_m) {
  const double mean_free_path = mean_free_path_1atm_m * 101325.0 / pressure_Pa;
  const double knudsen = 2.0 * mean_free_path / particle_diameter_m;
  return 1.0 + knudsen * (1.257 + 0.4 * std::exp(-1.1 / knudsen));
}

/// The schema entries of the slip correction, for the plugins that offer it.
#define GRAINFLOW_SLIP_SCHEMA_ENTRIES                                                                                 \
  "\"slip_correction\": {\"type\": \"boolean\", \"default\": true, "                                                   \
  "\"description\": \"Divide by the Cunningham slip factor Cc (about 1.0008 at 1 atm, 11.7 at 10 Pa).\"}, "             \
  "\"mean_free_path_1atm_m\": {\"type\": \"number\", \"unit\": \"m\", \"default\": 6.6e-8, \"exclusiveMinimum\": 0, " \
  "\"description\": \"Mean free path of the gas at 101325 Pa; it scales as 1/P.\"}"

}  // namespace grainflow::drag
