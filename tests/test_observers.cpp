// Observers of general measurements: the force on each patch (wall_forces) on a block at
// rest on an incline, and the angle of repose of a synthetic heap from particles and from
// the grid.
#include "run.hpp"
#include "simulation.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>

using namespace grainflow;
using nlohmann::json;

namespace {

/// A view's samples at a point and at many points, from one function of the point.
void set_samples(ObserverView& view, const std::function<FieldSample(const Eigen::Vector3d&)>& at) {
  view.sample = at;
  view.samples = [at](std::span<const Eigen::Vector3d> points) {
    std::vector<FieldSample> samples;
    for (const Eigen::Vector3d& x : points) samples.push_back(at(x));
    return samples;
  };
}

constexpr double kDegree = std::numbers::pi / 180;

/// A 2-D block of grains (24 x 5 lattice sites of 2.5 mm, 60 mm along the slope) on a plane
/// inclined at `degrees` across the whole domain, with the paper's wall friction mu_w.
json incline_case(double degrees, double wall_friction, const std::string& out) {
  const double slope = std::tan(degrees * kDegree);
  const auto height = [&](double x) { return 0.05 - slope * (x - 0.075); };  // of the plane
  return {
      {"dimensions", 2},
      {"geometry",
       {{"domain", {{"min_m", {0, 0, 0}}, {"max_m", {0.15, 0.0025, 0.1}}}},
        {"patches",
         {{{"name", "incline"},
           {"vertices_m",
            {{0, 0, height(0)}, {0.15, 0, height(0.15)}, {0.15, 0.0025, height(0.15)}, {0, 0.0025, height(0)}}}}}}}},
      {"bed",
       {{"min_m", {0.045, 0, 0}},
        {"counts", {24, 1, int((height(0.075) + 5 * 2.5e-3) / 2.5e-3)}},
        {"spacing_m", 2.5e-3},
        {"packing_fraction", 0.6},
        {"fill_from_m", {0.075, 0.00125, height(0.075) + 1e-3}}}},
      {"constitutive", {{"model", "almansi"}}},
      {"boundary", {{"model", "mirror_walls"}, {"parameters", {{"wall_friction", wall_friction}}}}},
      {"run",
       {{"end_time_s", 0.06},
        {"settle", {{"max_speed_m_per_s", 5e-4}, {"hold_time_s", 0.005}, {"max_time_s", 0.1}, {"on_timeout", "continue"}}}}},
      {"sph", {{"integrator", "leapfrog"}, {"courant_number", 0.7}}},
      {"output", {{"directory", out}, {"snapshot_interval_s", 0}, {"series_interval_s", 0.01}}},
      {"observers", {{{"model", "wall_forces"}, {"parameters", {{"patches", {"incline", "z_min"}}}}}}}};
}

}  // namespace

TEST_CASE("a block at rest on an incline: the incline carries its weight, its friction the part along the slope") {
  // Reference: the balance of forces on a block at rest on a plane inclined at theta: the
  // plane carries the weight W, W cos(theta) along its normal (the mirror ghosts' pair
  // forces) and W sin(theta) along the slope (section 3's wall friction; the ghosts' copied
  // stress adds shear of its own). 10 degrees, mu_w = 0.6 (> tan 10 degrees): measured over
  // 60 ms after settling, the load along gravity is 0.9995 W and the load along the slope
  // 0.99 W sin(theta) (0.1 s). Tolerances: 2 % of W along gravity, 10 % of W sin(theta) along
  // the slope, no particle through the plane, and the grains within h of the plane held: their
  // median speed below 5 mm/s, where a block sliding without friction would be at
  // g sin(theta) t = 0.1 m/s (measured: 1.5 mm/s, the bed not fully settled; one toe particle
  // at 0.1 m/s).
  test::TempDir out("grainflow-incline");
  Simulation simulation(test::resolve(incline_case(10, 0.6, out.path().string())));
  RunOptions options;
  options.output_directory = out.path();
  REQUIRE(run(simulation, options) == exit_ok);

  const Geometry& g = simulation.geometry();
  const Patch& incline = g.patches[std::size_t(g.find("incline"))];
  const ParticleStore& store = simulation.solver().store();
  const auto& f = simulation.solver().fields();
  int below = 0;
  std::vector<double> speeds_at_wall;
  for (std::size_t i = 0; i < store.size(); ++i) {
    Eigen::Vector3d x, u;
    for (int a = 0; a < 3; ++a) {
      x[a] = store.component(f.position, a)[i];
      u[a] = store.component(f.velocity, a)[i];
    }
    const double d = incline.signed_distance_m(x) * (incline.normal[2] > 0 ? 1 : -1);  // above the plane: > 0
    if (d < 0) ++below;
    if (d < store.component(f.smoothing_length, 0)[i]) speeds_at_wall.push_back(u.norm());
  }
  CHECK(below == 0);
  REQUIRE(!speeds_at_wall.empty());
  std::sort(speeds_at_wall.begin(), speeds_at_wall.end());
  const double median_speed = speeds_at_wall[speeds_at_wall.size() / 2];
  INFO("speeds within h of the plane: median " << median_speed << ", largest " << speeds_at_wall.back() << " m/s of "
                                               << speeds_at_wall.size());
  CHECK(median_speed < 5e-3);

  json summary;
  std::ifstream(out.path() / "summary.json") >> summary;
  const json& load = summary["wall_forces"]["incline"];
  const Eigen::Vector3d force(load["mean_force_N"][0], load["mean_force_N"][1], load["mean_force_N"][2]);
  const double weight = simulation.solver().total_mass_kg() * 9.81;
  const double theta = 10 * kDegree;
  const Eigen::Vector3d downhill(std::cos(theta), 0, -std::sin(theta));
  INFO("mean force on the incline " << force.transpose() << " N, weight " << weight << " N");
  CHECK(load["mean_load_over_weight"].get<double>() == doctest::Approx(1.0).epsilon(0.02).scale(0));
  CHECK(force.dot(downhill) == doctest::Approx(weight * std::sin(theta)).epsilon(0.1).scale(0));
  // The floor below the plane holds nothing.
  CHECK(summary["wall_forces"]["z_min"]["mean_load_over_weight"].get<double>() == 0.0);
}

TEST_CASE("the forces attributed to the ghost images sum to the wall force") {
  // Reference: the attribution re-evaluates Eq 17's ghost pairs one at a time and sums them
  // per image: the same terms as the vectorised pass, in another order. Tolerance: 1e-12 of
  // the wall force's size (round-off).
  test::TempDir out("grainflow-incline-sum");
  json c = incline_case(10, 0.6, out.path().string());
  c["run"]["settle"]["max_time_s"] = 0.005;
  c["run"]["end_time_s"] = 0.002;
  Simulation simulation(test::resolve(c));
  RunOptions options;
  options.output_directory = out.path();
  REQUIRE(run(simulation, options) == exit_ok);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& image : simulation.solver().image_wall_force_N()) sum += image;
  const Eigen::Vector3d total = simulation.solver().wall_force_N();
  REQUIRE(total.norm() > 0);
  CHECK((sum - total).norm() < 1e-12 * total.norm());
  // Every image with a wall force names the patch that takes it.
  for (const GhostImage& image : simulation.solver().ghost_images())
    if (image.exerts_wall_force) CHECK(image.wall_patches[0] >= 0);
}

namespace {

/// The angle_of_repose observer on a 0.1 m x 0.1 m plane domain (x-z), gravity along -z.
ModelPtr<Observer> angle_observer(const Geometry& geometry, const json& parameters) {
  ModelContext context;
  context.dimensions = 2;
  context.geometry = &geometry;
  context.gravity_m_per_s2 = {0, 0, -9.81};
  context.name = "heap";
  return test::make_model<Observer>(PluginKind::observer, "angle_of_repose", parameters, context);
}

}  // namespace

TEST_CASE("angle_of_repose recovers a heap's slope from its particles and from the grid") {
  // Reference: a synthetic heap z < 0.06 - tan(30 deg) |x - 0.05| (m) filled with particles on
  // a 0.5 mm lattice, and the same heap as the packing fraction on a 1 mm grid. Tolerance:
  // 1 degree (the staircase of the columns, test_surface.cpp).
  const Geometry geometry = geometry_from_json(
      {{"domain", {{"min_m", {0, 0, 0}}, {"max_m", {0.1, 0.001, 0.1}}}}}, 2);
  const double slope = std::tan(30 * kDegree);
  const auto inside = [&](double x, double z) { return z < 0.06 - slope * std::abs(x - 0.05); };
  std::array<std::vector<double>, 3> x;
  for (double px = 0.25e-3; px < 0.1; px += 0.5e-3)
    for (double pz = 0.25e-3; inside(px, pz); pz += 0.5e-3) {
      x[0].push_back(px);
      x[1].push_back(0.0005);
      x[2].push_back(pz);
    }
  FieldGrid grid{geometry.domain_min_m, 1e-3, {100, 1, 100}, std::vector<FieldSample>(100 * 100)};
  for (int k = 0; k < 100; ++k)
    for (int i = 0; i < 100; ++i) {
      const Eigen::Vector3d c = grid.centre(i, 0, k);
      grid.samples[std::size_t(k * 100 + i)].packing_fraction = inside(c[0], c[2]) ? 0.6 : 0.0;
    }
  ObserverView view;
  view.particles.count = x[0].size();
  for (int a = 0; a < 3; ++a) view.particles.position_m[a] = x[a].data();
  view.geometry = &geometry;
  view.grid = [&]() -> const FieldGrid& { return grid; };
  for (const char* from : {"particles", "grid"}) {
    CAPTURE(from);
    ModelPtr<Observer> observer = angle_observer(geometry, {{"surface_from", from}});
    const json s = observer->summary(view);
    CHECK(s["left_deg"].get<double>() == doctest::Approx(30).epsilon(1.0 / 30).scale(0));
    CHECK(s["right_deg"].get<double>() == doctest::Approx(30).epsilon(1.0 / 30).scale(0));
    CHECK(s["split_m"].get<double>() == doctest::Approx(0.05).epsilon(0.05).scale(0));
    std::vector<double> row;
    observer->row(view, row);
    CHECK(row.size() == observer->columns().size());
  }
  // A region that leaves out the right flank measures the left one only.
  ModelPtr<Observer> left = angle_observer(geometry, {{"region_max_m", {0.05, 0.001, 0.1}}, {"split_m", 0.05}});
  const json s = left->summary(view);
  CHECK(s["left_deg"].get<double>() == doctest::Approx(30).epsilon(1.0 / 30).scale(0));
  CHECK(s["right_deg"].is_null());
}

TEST_CASE("the core's force balance counts the walls' friction: a column held by Coulomb side walls") {
  // Reference: static equilibrium, the walls together carry the grains' weight. A 2-D column
  // 30 mm wide and 60 mm high between Coulomb walls (mu_w 0.3), settled, then 20 ms: its side
  // walls hold a share of the weight by friction alone (their normal is horizontal), measured
  // 0.16 W, which a balance of the ghosts' pair forces alone misses (it read 0.84 W here and
  // 0.68 W for a 100 mm column). Measured balance: 0.9999 W. Tolerances: the balance within
  // 3 % of W over the last 5 ms; the side walls' share above 0.1 W.
  test::TempDir out("grainflow-column-friction");
  const json summary = test::run_to_summary(
      test::source_dir() / "cases" / "column.json",
      {"dimensions=2", "geometry.domain.max_m=[0.03,0.005,0.08]", "bed.counts=[12,1,24]", "bed.spacing_m=0.0025",
       "boundary.parameters.friction_law=coulomb", "sph.integrator=leapfrog", "sph.courant_number=0.7",
       "run.end_time_s=0.02", "run.threads=1", "output.snapshot_interval_s=0",
       R"(observers=[{"model": "wall_forces", "parameters": {"patches": ["x_min", "x_max", "z_min"]}}])"},
      out.path());
  const json& walls = summary["wall_forces"];
  const double side_share =
      walls["x_min"]["mean_load_over_weight"].get<double>() + walls["x_max"]["mean_load_over_weight"].get<double>();
  INFO("side walls " << side_share << " W, floor " << walls["z_min"]["mean_load_over_weight"] << " W, balance "
                     << summary["force_balance"]);
  CHECK(side_share > 0.1);
  CHECK(summary["force_balance"]["vertical_force_over_weight"].get<double>() == doctest::Approx(1.0).epsilon(0.03).scale(0));
}

namespace {

/// A box 0.1 m wide, depth_m deep and 0.2 m high whose outlet, the patch "slit", lies in the
/// plane z = 0.1 m from x = 0.045 to 0.055 m.
Geometry slit_geometry(double depth_m, int dimensions) {
  return geometry_from_json(
      {{"domain", {{"min_m", {0, 0, 0}}, {"max_m", {0.1, depth_m, 0.2}}}},
       {"patches",
        {{{"name", "slit"},
          {"vertices_m", {{0.045, 0, 0.1}, {0.055, 0, 0.1}, {0.055, depth_m, 0.1}, {0.045, depth_m, 0.1}}}}}}},
      dimensions);
}

/// The hopper observer on that geometry (glass beads under gravity along -z).
ModelPtr<Observer> hopper_observer(const Geometry& geometry, int dimensions, const json& parameters, bool with_air) {
  ModelContext context;
  context.dimensions = dimensions;
  context.geometry = &geometry;
  context.gravity_m_per_s2 = {0, 0, -9.81};
  context.particle_density_kg_per_m3 = 2500;
  context.initial_spacing_m = 1e-3;
  context.with_air = with_air;
  context.name = "hopper";
  return test::make_model<Observer>(PluginKind::observer, "hopper", parameters, context);
}

}  // namespace

TEST_CASE("hopper's flow pattern and piles: a funnel's still sides against mass flow; the bin's top and stress ratios") {
  // Reference: the definitions (plugins/observers/hopper/hopper.cpp, FlowPattern and
  // stress_ratios) on a synthetic hopper: a block of grains on a 1 mm lattice above the
  // outlet plane z = 0.1 m, x in (0, 0.1) m, and a pile below it at rest, which does not
  // count in the flow pattern. In funnel flow only the middle half (|x - 0.05| < 0.025 m)
  // falls, at 0.1 m/s: the still fraction is the outer half's share, and the outer grains'
  // median speed over the middle's is zero; in mass flow all fall: none at rest, a ratio of
  // one. The bin's top is its highest particle (z = 0.0995 m); the stresses, tau_xx = -2 Pa and
  // tau_zz = -3 Pa in the bin, -1 and -4 Pa above it, give the ratios 2/3 and 1/4. Exact: no
  // tolerance beyond round-off.
  const Geometry geometry = slit_geometry(0.001, 2);
  std::array<std::vector<double>, 3> x, u;
  std::size_t outer_above = 0, above = 0;
  for (double px = 0.5e-3; px < 0.1; px += 1e-3)
    for (double pz = 0.0505; pz < 0.15; pz += 1e-3) {
      x[0].push_back(px);
      x[1].push_back(0.0005);
      x[2].push_back(pz);
      if (pz > 0.1) {
        ++above;
        outer_above += std::abs(px - 0.05) >= 0.025 ? 1 : 0;
      }
    }
  for (auto& c : u) c.assign(x[0].size(), 0.0);
  std::vector<double> tau_xx, tau_zz;
  for (double z : x[2]) {
    tau_xx.push_back(z < 0.1 ? -2 : -1);
    tau_zz.push_back(z < 0.1 ? -3 : -4);
  }
  const std::vector<double> zero(x[0].size(), 0.0);
  ObserverView view;
  view.particles.count = x[0].size();
  for (int a = 0; a < 3; ++a) {
    view.particles.position_m[a] = x[a].data();
    view.particles.velocity_m_per_s[a] = u[a].data();
  }
  view.particles.stress_Pa = {tau_xx.data(), zero.data(), tau_zz.data(), zero.data(), zero.data(), zero.data()};
  view.geometry = &geometry;
  set_samples(view, [](const Eigen::Vector3d&) { return FieldSample{}; });
  const auto pattern = [&](bool funnel) {
    for (std::size_t i = 0; i < x[0].size(); ++i)
      u[2][i] = x[2][i] > 0.1 && (!funnel || std::abs(x[0][i] - 0.05) < 0.025) ? -0.1 : 0.0;
    ModelPtr<Observer> observer = hopper_observer(geometry, 2, json::object(), false);
    observer->start(view);
    const auto names = observer->columns();
    std::vector<double> row;
    observer->row(view, row);
    REQUIRE(row.size() == names.size());
    const auto at = [&](const char* name) {
      return row[std::size_t(std::find(names.begin(), names.end(), name) - names.begin())];
    };
    CHECK(at("bin_top_m") == doctest::Approx(0.0995));
    CHECK(at("bin_stress_ratio") == doctest::Approx(2.0 / 3.0));
    CHECK(at("hopper_stress_ratio") == doctest::Approx(0.25));
    return std::pair{at("hopper_still_fraction"), at("hopper_outer_over_middle_speed")};
  };
  const auto [funnel_still, funnel_ratio] = pattern(true);
  CHECK(funnel_still == doctest::Approx(double(outer_above) / double(above)));
  CHECK(funnel_ratio == 0.0);
  const auto [mass_still, mass_ratio] = pattern(false);
  CHECK(mass_still == 0.0);
  CHECK(mass_ratio == doctest::Approx(1.0));
}

namespace {

/// An air solver whose fields are set by hand: 2 x 1 x 4 cells of 0.05 m from the origin.
struct HandSetAir final : AirSolver {
  std::vector<double> zero = std::vector<double>(8, 0.0), up_velocity, up_drag, pressure;
  AirGrid grid() const override { return {{2, 1, 4}, 0.05, {0, 0, 0}, {false, false, false}}; }
  double max_time_step_s() const override { return 1; }
  void advance(double, const AirCoupling&) override {}
  AirStepReport last_step() const override { return {}; }
  std::array<std::span<const double>, 3> drag_on_grains_N_per_m3() const override { return {zero, zero, up_drag}; }
  std::array<std::span<const double>, 3> velocity_m_per_s() const override { return {zero, zero, up_velocity}; }
  std::span<const double> pressure_Pa() const override { return pressure; }
  std::array<std::span<const double>, 3> pressure_gradient_Pa_per_m() const override { return {zero, zero, zero}; }
  double gas_density_kg_per_m3() const override { return 1.2; }
  double gas_viscosity_Pa_s() const override { return 1.8e-5; }
  double ambient_pressure_Pa() const override { return 1e5; }
  std::vector<double> save_state() const override { return {}; }
  void restore_state(std::span<const double>) override {}
};

}  // namespace

TEST_CASE("hopper's air at the outlet: S_pz, the grains' and the air's velocity and their slip in its layer, the bin's pressure") {
  // Reference: the definitions (plugins/observers/hopper/hopper.cpp, OutletLayer and
  // bin_pressure_Pa) on hand-set fields. The outlet plane z = 0.1 m; S_pz's layer 20 mm above
  // it is the cell row 0.10-0.15 m, both cells within x = 0.02-0.08 m: solid fractions 0.2
  // and 0.6, grains falling at 0.2 and 0.4 m/s (sampled at the cell centres), air rising at
  // 0.1 and 0.3 m/s, drag up 100 and 300 N/m^3. So, weighted by the solid fraction: grains
  // -0.35 m/s, air 0.25 m/s, slip 0.6 m/s; S_pz over gravity 400 / (0.8 rho_p g). The bin's
  // cells (centres below the plane): pressures 10, 20, 30, 50 Pa, median 25 Pa. Exact.
  const Geometry geometry = slit_geometry(0.05, 3);
  HandSetAir air;
  air.up_velocity = {0, 0, 0, 0, 0.1, 0.3, 0, 0};  // cells x fastest, then z
  air.up_drag = {0, 0, 0, 0, 100, 300, 0, 0};
  air.pressure = {10, 30, 20, 50, 0, 0, 0, 0};
  const std::vector<double> solid = {0, 0, 0, 0, 0.2, 0.6, 0, 0};
  const AirView air_view{&air, solid};
  std::array<std::vector<double>, 3> x = {std::vector<double>{0.05}, {0.025}, {0.15}};
  std::array<std::vector<double>, 3> u = {std::vector<double>{0}, {0}, {0}};
  const std::vector<double> stress(1, 0.0), bulk_density(1, 1500.0);
  ObserverView view;
  view.particles.count = 1;
  for (int a = 0; a < 3; ++a) {
    view.particles.position_m[a] = x[a].data();
    view.particles.velocity_m_per_s[a] = u[a].data();
  }
  for (auto& component : view.particles.stress_Pa) component = stress.data();
  view.particles.bulk_density_kg_per_m3 = bulk_density.data();
  view.geometry = &geometry;
  view.air = &air_view;
  set_samples(view, [](const Eigen::Vector3d& at) {
    FieldSample s;
    s.weight = 1;
    s.velocity_m_per_s = {0, 0, at[0] < 0.05 ? -0.2 : -0.4};
    return s;
  });
  ModelPtr<Observer> observer =
      hopper_observer(geometry, 3, {{"interaction_time_s", 0.0}, {"bin_pressure_times_s", {0.0}}}, true);
  observer->start(view);
  std::vector<double> row;
  observer->row(view, row);
  const json s = observer->summary(view);
  const json& layer = s["interaction_over_gravity"];
  CHECK(layer["grain_velocity_up_m_per_s"].get<double>() == doctest::Approx(-0.35));
  CHECK(layer["air_velocity_up_m_per_s"].get<double>() == doctest::Approx(0.25));
  CHECK(layer["slip_m_per_s"].get<double>() == doctest::Approx(0.6));
  CHECK(layer["value"].get<double>() == doctest::Approx(400 / (0.8 * 2500 * 9.81)));
  CHECK(layer["value_over_slip_s_per_m"].get<double>() == doctest::Approx(400 / (0.8 * 2500 * 9.81) / 0.6));
  CHECK(s["bin_pressure"][0]["median_gauge_pressure_Pa"].get<double>() == doctest::Approx(25));
}

TEST_CASE("a run whose deposit region is empty at the start continues from its checkpoint") {
  // The poured heap's floor holds no grain at t = 0, so the deposit observer's initial front,
  // height and packing are NaN, kept in the checkpoint as null. Continuing such a run used to
  // stop with an internal error (null is not a number). Reference: the straight run; the
  // continued run's summary must give the same initial state (null) and final packing.
  test::TempDir dir("grainflow-poured-resume");
  const std::string heap_case = (test::source_dir() / "cases/validation/poured_heap_2d.json").string();
  const std::string settings = " --set run.settle.enabled=false --set output.snapshot_interval_s=1 --overwrite";
  const auto out = [&](const char* name) { return " --out '" + (dir.path() / name).string() + "'"; };
  REQUIRE(test::run_cli("run " + heap_case + settings + " --set run.end_time_s=0.002" + out("straight")).exit_code == 0);
  REQUIRE(test::run_cli("run " + heap_case + settings + " --set run.end_time_s=0.001" + out("first")).exit_code == 0);
  const auto continued = test::run_cli("run " + heap_case + settings + " --set run.end_time_s=0.002 --from '" +
                                       (dir.path() / "first/final.chk").string() + "'" + out("continued"));
  CAPTURE(continued.output);
  REQUIRE(continued.exit_code == 0);
  const auto summary = [&](const char* name) {
    std::ifstream in(dir.path() / name / "summary.json");
    return nlohmann::json::parse(in).at("deposit");
  };
  CHECK(summary("continued").at("initial").at("packing").is_null());
  CHECK(summary("continued").at("initial") == summary("straight").at("initial"));
  CHECK(summary("continued").at("particles") == summary("straight").at("particles"));
}
