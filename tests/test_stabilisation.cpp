// The stabilisation (sph.stabilisation, docs/model.md section 1): Balsara's switch keeps
// Monaghan's artificial viscosity in compression and takes it away in shear.
//
// Reference: for a velocity field the viscous part of the acceleration is a(with the term)
// - a(alpha = beta = 0), and its power per unit mass sum_i u_i . a_i^visc is the rate at
// which the term dissipates kinetic energy (Monaghan, Rep. Prog. Phys. 68, 2005, section 4).
// A doubly periodic 2-D box (every particle interior), the law's stress zero at F = I, so
// the pair forces are the viscous term alone; the fields vary along one axis:
// - pure shear u = (U sin(k z), 0, 0): div u = 0 and |curl u| = U k |cos(k z)|; Balsara's f
//   is 0 up to round-off, so the switched term dissipates nothing (tolerance: 1e-9 of
//   Monaghan's power, round-off in the corrected velocity gradient);
// - pure compression u = (U sin(k x), 0, 0): curl u = 0, f = |div u| / (|div u| + 1e-4 c/h)
//   with |div u| up to U k = 393 /s against 1e-4 c/h of about 10 /s; the switched term keeps
//   Monaghan's power within 10 % (f drops only near the zeros of cos(k x));
// - a front, u = (U, 0, 0) for x < 8 mm and (-U, 0, 0) above (two blocks colliding, and
//   parting across the periodic faces): f is 1 where the particles converge, so the switched
//   term keeps Monaghan's power within 10 %.
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace grainflow;
using nlohmann::json;

namespace {

/// 16 x 16 particles at 1 mm in a doubly periodic plane, no gravity, `law`, the stabilisation
/// and Monaghan's coefficients as given; the velocity u_x = U sin(k s), s = x or z as `along`
/// says, k = 2 pi / 16 mm, U = 1 m/s. Returns sum_i u_i . a_i [W/kg summed over particles].
double power_per_mass(const std::string& law, const std::string& stabilisation, double alpha, double beta, int along,
                      bool blocks) {
  const json c = {
      {"dimensions", 2},
      {"gravity_m_per_s2", {0, 0, 0}},
      {"geometry",
       {{"domain", {{"min_m", {0, 0, 0}}, {"max_m", {0.016, 0.005, 0.016}}}},
        {"faces", {{"x_min", "periodic"}, {"x_max", "periodic"}, {"z_min", "periodic"}, {"z_max", "periodic"}}}}},
      {"bed", {{"min_m", {0, 0, 0}}, {"counts", {16, 1, 16}}, {"spacing_m", 1e-3}}},
      {"constitutive", {{"model", law}}},
      {"sph",
       {{"stabilisation", stabilisation}, {"artificial_viscosity_alpha", alpha}, {"artificial_viscosity_beta", beta}}}};
  Simulation simulation(test::resolve(c));
  SphSolver& solver = simulation.solver();
  ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  const double k = 2 * M_PI / 0.016, U = 1.0;
  for (std::size_t i = 0; i < store.size(); ++i) {
    const double s = store.component(f.position, along)[i];
    store.component(f.velocity, 0)[i] = blocks ? (s < 0.008 ? U : -U) : U * std::sin(k * s);
  }
  solver.evaluate_current_state();
  const auto a = solver.acceleration_m_per_s2();
  double power = 0;
  for (std::size_t i = 0; i < store.size(); ++i) power += store.component(f.velocity, 0)[i] * a[3 * i];
  return power;
}

/// The viscous term's power: with the term minus without it.
double viscous_power(const std::string& law, const std::string& stabilisation, int along, bool blocks = false) {
  return power_per_mass(law, stabilisation, 0.1, 0.2, along, blocks) -
         power_per_mass(law, stabilisation, 0, 0, along, blocks);
}

}  // namespace

TEST_CASE("Balsara's switch: no dissipation in pure shear, Monaghan's in pure compression and at a front") {
  for (const std::string law : {"mu_i", "drucker_prager"}) {
    CAPTURE(law);
    constexpr int x = 0, z = 2;
    const double shear_monaghan = viscous_power(law, "monaghan", z);
    const double shear_balsara = viscous_power(law, "balsara", z);
    CHECK(shear_monaghan < 0);  // Monaghan's term dissipates shear
    CHECK(std::abs(shear_balsara) < 1e-9 * std::abs(shear_monaghan));

    const double compression_monaghan = viscous_power(law, "monaghan", x);
    const double compression_balsara = viscous_power(law, "balsara", x);
    CHECK(compression_monaghan < 0);
    CHECK(compression_balsara / compression_monaghan == doctest::Approx(1.0).epsilon(0.1).scale(0));

    // A front (two blocks colliding at 2 U): Balsara's switch is 1 there, up to the noise floor.
    CHECK(viscous_power(law, "balsara", x, true) / viscous_power(law, "monaghan", x, true) ==
          doctest::Approx(1.0).epsilon(0.1).scale(0));
  }
}

TEST_CASE("a case without sph.stabilisation gets its law's: the paper's laws Monaghan's term, the conventional Balsara's") {
  for (const auto& [law, expected] : {std::pair{std::string("almansi"), Stabilisation::monaghan},
                                      std::pair{std::string("infinitesimal"), Stabilisation::monaghan},
                                      std::pair{std::string("mu_i"), Stabilisation::balsara},
                                      std::pair{std::string("drucker_prager"), Stabilisation::balsara}}) {
    CAPTURE(law);
    json c = json::parse(R"({
      "geometry": {"domain": {"min_m": [0, 0, 0], "max_m": [0.02, 0.005, 0.02]}},
      "bed": {"min_m": [0, 0, 0], "counts": [4, 2, 4], "spacing_m": 2.5e-3}})");
    c["constitutive"] = {{"model", law}};
    Simulation simulation(test::resolve(c));
    CHECK(simulation.solver().settings().stabilisation == expected);
  }
}
