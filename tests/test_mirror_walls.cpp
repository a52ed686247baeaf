// The mirror_walls boundary: ghosts, plates, wall friction and no penetration.
#include "run.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <fstream>

using namespace grainflow;
using nlohmann::json;

namespace {

test::ModelOnGeometry<Boundary> make_boundary(const json& geometry, const json& parameters = json::object()) {
  return test::make_on_geometry<Boundary>(PluginKind::boundary, "mirror_walls", geometry, parameters);
}

/// A few particles in plain arrays, viewed as the core views them.
struct Particles {
  std::array<std::vector<double>, 3> x, v, X, previous;
  std::array<std::vector<double>, 6> stress;
  std::vector<double> h;
  std::array<std::vector<double>, 3> wall_acceleration;
  void add(const Eigen::Vector3d& position, const Eigen::Vector3d& before, const Eigen::Vector3d& velocity,
           const Eigen::Matrix3d& s, double smoothing) {
    for (int a = 0; a < 3; ++a) {
      x[a].push_back(position[a]);
      X[a].push_back(position[a]);
      previous[a].push_back(before[a]);
      v[a].push_back(velocity[a]);
    }
    const double comps[6] = {s(0, 0), s(1, 1), s(2, 2), s(0, 1), s(1, 2), s(2, 0)};
    for (int c = 0; c < 6; ++c) stress[c].push_back(comps[c]);
    h.push_back(smoothing);
  }
  /// The view of one step of `dt_s` in which the wall ghosts push every particle up (+z) at
  /// `push_m_per_s2`, as the core hands a boundary its ghosts' acceleration.
  ParticleView view_pushed_up(double push_m_per_s2, double dt_s) {
    for (int a = 0; a < 3; ++a) wall_acceleration[a].assign(h.size(), a == 2 ? push_m_per_s2 : 0.0);
    ParticleView p = view();
    for (int a = 0; a < 3; ++a) p.wall_acceleration_m_per_s2[a] = wall_acceleration[a].data();
    p.time_step_s = dt_s;
    return p;
  }
  ParticleView view() {
    ParticleView p;
    p.count = h.size();
    for (int a = 0; a < 3; ++a) {
      p.position_m[a] = x[a].data();
      p.velocity_m_per_s[a] = v[a].data();
      p.reference_position_m[a] = X[a].data();
      p.previous_position_m[a] = previous[a].data();
    }
    for (int c = 0; c < 6; ++c) p.stress_Pa[c] = stress[c].data();
    p.smoothing_length_m = h.data();
    return p;
  }
};

/// The ghosts a boundary makes of the particles within `layer_m` of its walls, with their
/// image table.
struct Imaged {
  std::vector<GhostImage> images;
  std::vector<Ghost> ghosts;
};
Imaged ghosts_of(const test::ModelOnGeometry<Boundary>& boundary, Particles& particles, double layer_m) {
  Imaged made;
  boundary->make_ghosts(particles.view(), layer_m, made.images, made.ghosts);
  return made;
}

const json hopper_walls = json::parse(R"({
  "domain": {"min_m": [0, 0, 0], "max_m": [0.1, 0.005, 0.25]},
  "patches": [
    {"name": "left", "min_m": [0, 0, 0.1], "max_m": [0.03, 0.005, 0.1]},
    {"name": "slit", "min_m": [0.03, 0, 0.1], "max_m": [0.07, 0.005, 0.1], "removable": true},
    {"name": "right", "min_m": [0.07, 0, 0.1], "max_m": [0.1, 0.005, 0.1]}]})");
const json box = json::parse(R"({"domain": {"min_m": [0, 0, 0], "max_m": [0.1, 0.005, 0.25]}})");

}  // namespace

TEST_CASE("a plate hides the particles on one side from those on the other, not through its slit") {
  auto b = make_boundary(hopper_walls);
  CHECK(b->filters_pairs());
  CHECK_FALSE(b->pair_visible({0.02, 0.002, 0.101}, {0.02, 0.002, 0.099}));  // across the left plate
  CHECK_FALSE(b->pair_visible({0.05, 0.002, 0.101}, {0.05, 0.002, 0.099}));  // across the closed slit
  b.remove("slit");
  CHECK(b->pair_visible({0.05, 0.002, 0.101}, {0.05, 0.002, 0.099}));        // through the open slit
  CHECK_FALSE(b->pair_visible({0.029, 0.002, 0.101}, {0.031, 0.002, 0.0985}));  // crossing at x = 29.4 mm
  CHECK(b->pair_visible({0.02, 0.002, 0.101}, {0.025, 0.002, 0.103}));       // same side
  CHECK_THROWS(b.remove("left"));
}

TEST_CASE("plate ghosts exist only over the plate and act only on their source's side") {
  auto b = make_boundary(hopper_walls);
  b.remove("slit");
  Particles p;
  const Eigen::Matrix3d zero = Eigen::Matrix3d::Zero();
  p.add({0.02, 0.0025, 0.101}, {0.02, 0.0025, 0.101}, {0, 0, 0}, zero, 1.6e-3);  // over the left plate
  p.add({0.05, 0.0025, 0.101}, {0.05, 0.0025, 0.101}, {0, 0, 0}, zero, 1.6e-3);  // over the open slit
  const auto [images, ghosts] = ghosts_of(b, p, 3.5e-3);
  int plate_ghosts_of_0 = 0, plate_ghosts_of_1 = 0;
  for (const Ghost& g : ghosts) {
    const GhostImage& im = images[g.image];
    if (im.tag < 0) continue;
    (g.source == 0 ? plate_ghosts_of_0 : plate_ghosts_of_1)++;
    const Eigen::Vector3d source(p.x[0][g.source], p.x[1][g.source], p.x[2][g.source]);
    const Eigen::Vector3d ghost = im.position_map * source + im.position_offset_m;
    CHECK(ghost[2] == doctest::Approx(0.099));
    CHECK(im.velocity_map(2, 2) == -1);
    CHECK(b->ghost_visible(im, source, {0.021, 0.0025, 0.102}));        // same side as the source
    CHECK_FALSE(b->ghost_visible(im, source, {0.021, 0.0025, 0.0985}));  // under the plate
  }
  CHECK(plate_ghosts_of_0 > 0);
  CHECK(plate_ghosts_of_1 == 0);
}

TEST_CASE("no particle passes through a wall or a plate, but through the open slit it may") {
  auto b = make_boundary(hopper_walls);
  b.remove("slit");
  Particles p;
  const Eigen::Matrix3d zero = Eigen::Matrix3d::Zero();
  p.add({0.02, 0.0025, 0.0995}, {0.02, 0.0025, 0.1002}, {0, 0, -1}, zero, 1.6e-3);  // through the left plate
  p.add({0.05, 0.0025, 0.0995}, {0.05, 0.0025, 0.1002}, {0, 0, -1}, zero, 1.6e-3);  // through the slit
  p.add({0.05, 0.0025, -0.0003}, {0.05, 0.0025, 0.0002}, {0, 0, -1}, zero, 1.6e-3); // through the floor
  p.add({-0.0002, 0.0025, 0.05}, {0.0001, 0.0025, 0.05}, {-1, 0, 0}, zero, 1.6e-3); // through a side wall
  // In the corner of the right plate and the side wall x = 0.1: overshooting the wall in the
  // step it crosses the plate's plane, it must not slip under the plate.
  p.add({0.1002, 0.0025, 0.0998}, {0.0995, 0.0025, 0.1003}, {1, 0, -1}, zero, 1.6e-3);
  ParticleView view = p.view();
  const BoundaryStepReport report = b->after_step(view);
  CHECK(report.reflected == 4);
  CHECK(p.x[0][4] == doctest::Approx(0.0998));
  CHECK(p.x[2][4] == doctest::Approx(0.1002));
  CHECK(p.x[2][0] == doctest::Approx(0.1005));
  CHECK(p.v[2][0] == 0);
  CHECK(p.x[2][1] == doctest::Approx(0.0995));
  CHECK(p.v[2][1] == -1);
  CHECK(p.x[2][2] == doctest::Approx(0.0003));
  CHECK(p.x[0][3] == doctest::Approx(0.0002));
}

TEST_CASE("wall friction stops wall-parallel motion while |tau_tn/tau_nn| < mu_w, and not beyond") {
  // Reference: section 3, mu_w = 0.3, factor 0.95 per step within h of a solid wall.
  auto b = make_boundary(box);
  Particles p;
  Eigen::Matrix3d sticking = Eigen::Matrix3d::Zero(), sliding = Eigen::Matrix3d::Zero();
  sticking(2, 2) = -1000;
  sticking(0, 2) = sticking(2, 0) = 200;  // ratio 0.2 < 0.3
  sliding(2, 2) = -1000;
  sliding(0, 2) = sliding(2, 0) = 400;  // ratio 0.4
  p.add({0.05, 0.0025, 0.001}, {0.05, 0.0025, 0.001}, {0.01, 0.002, -0.001}, sticking, 1.6e-3);
  p.add({0.05, 0.0025, 0.001}, {0.05, 0.0025, 0.001}, {0.01, 0.002, -0.001}, sliding, 1.6e-3);
  p.add({0.05, 0.0025, 0.01}, {0.05, 0.0025, 0.01}, {0.01, 0.002, -0.001}, sticking, 1.6e-3);  // farther than h
  ParticleView view = p.view();
  const BoundaryStepReport report = b->after_step(view);
  CHECK(report.damped == 1);
  CHECK(p.v[0][0] == doctest::Approx(0.0095));
  CHECK(p.v[1][0] == doctest::Approx(0.0019));
  CHECK(p.v[2][0] == doctest::Approx(-0.001));  // the normal component is left alone
  CHECK(p.v[0][1] == doctest::Approx(0.01));
  CHECK(p.v[0][2] == doctest::Approx(0.01));
}

TEST_CASE("Coulomb wall friction: the wall-parallel velocity loses mu_w times the normal impulse, and sticks below it") {
  // Reference: Coulomb's law at a wall, impulse form (as DEM walls and MPM frictional contact
  // apply it): over a step dt the wall's normal impulse per unit mass is a_wall.n dt, and the
  // tangential velocity falls by mu_w times that, or to zero where it is smaller. mu_w = 0.5,
  // a_wall.n = 9.81 m/s^2, dt = 1e-4 s: 4.905e-4 m/s a step. Tolerance 1e-12. The ghosts of a
  // Coulomb wall carry the mirrored stress (the wall has no shear but the friction).
  auto b = make_boundary(box, {{"friction_law", "coulomb"}, {"wall_friction", 0.5}});
  Particles p;
  const Eigen::Matrix3d stress = -1000 * Eigen::Matrix3d::Identity();
  p.add({0.05, 0.0025, 0.001}, {0.05, 0.0025, 0.001}, {0.01, 0.0, 0.0}, stress, 1.6e-3);    // sliding
  p.add({0.05, 0.0025, 0.001}, {0.05, 0.0025, 0.001}, {0.0002, 0.0, 0.0}, stress, 1.6e-3);  // sticks
  p.add({0.05, 0.0025, 0.01}, {0.05, 0.0025, 0.01}, {0.01, 0.0, 0.0}, stress, 1.6e-3);      // beyond h
  ParticleView view = p.view_pushed_up(9.81, 1e-4);
  const BoundaryStepReport report = b->after_step(view);
  CHECK(report.damped == 2);
  CHECK(p.v[0][0] == doctest::Approx(0.01 - 0.5 * 9.81 * 1e-4).epsilon(1e-12).scale(0));
  CHECK(p.v[0][1] == 0.0);
  CHECK(p.v[0][2] == 0.01);
  REQUIRE(report.friction_velocity_loss_m_per_s.size() == 6);  // the box's six faces
  CHECK(report.friction_velocity_loss_m_per_s[4][0] == doctest::Approx(0.5 * 9.81 * 1e-4 + 0.0002).epsilon(1e-12).scale(0));
  // A particle that fell through the floor in the step: the reflection is a normal impulse too.
  Particles fell;
  fell.add({0.05, 0.0025, -0.0001}, {0.05, 0.0025, 0.0001}, {0.01, 0.0, -0.002}, stress, 1.6e-3);
  ParticleView fell_view = fell.view();
  fell_view.time_step_s = 1e-4;
  b->after_step(fell_view);
  CHECK(fell.v[2][0] == 0.0);
  CHECK(fell.v[0][0] == doctest::Approx(0.01 - 0.5 * 0.002).epsilon(1e-12).scale(0));
  const auto [images, ghosts] = ghosts_of(b, p, 3e-3);
  REQUIRE(!images.empty());
  for (const GhostImage& image : images) CHECK(image.mirror_stress);
}

TEST_CASE("in the thin periodic slab a bulk particle has 20 to 60 neighbours, as in the paper") {
  // Reference: section 2.1, 20-60 particles within 2h. The 5 mm depth is less than twice
  // the support, so a particle meets neighbours and their periodic images both; ghost
  // copies count each once.
  json column = json::parse(R"({
    "geometry": {"domain": {"min_m": [0, 0, 0], "max_m": [0.02, 0.005, 0.03]},
                 "faces": {"y_min": "periodic", "y_max": "periodic"}},
    "bed": {"min_m": [0, 0, 0], "counts": [12, 3, 12], "spacing_m": 1.6666667e-3}
  })");
  Simulation simulation(test::resolve(column));
  SphSolver& solver = simulation.solver();
  solver.evaluate_current_state();
  const ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  int checked = 0;
  for (std::size_t i = 0; i < store.size(); ++i) {
    const double z = store.component(f.position, 2)[i], x = store.component(f.position, 0)[i];
    if (z < 0.005 || z > 0.015 || x < 0.005 || x > 0.015) continue;  // bulk, away from walls and surface
    const double within = store.component(f.neighbour_count, 0)[i];
    CHECK(within >= 20);
    CHECK(within <= 60);
    ++checked;
  }
  CHECK(checked > 0);
}

namespace {

/// A wall inclined at 30 degrees from the horizontal across the whole depth: the plane
/// z = 0.05 + tan(30 deg) x, from x = 0 to x = 0.1; its upward unit normal is
/// (-sin 30, 0, cos 30).
json incline() {
  const double rise = 0.1 * std::tan(M_PI / 6);
  return {{"domain", {{"min_m", {0, 0, 0}}, {"max_m", {0.1, 0.005, 0.25}}}},
          {"patches",
           {{{"name", "incline"},
             {"vertices_m", {{0, 0, 0.05}, {0.1, 0, 0.05 + rise}, {0.1, 0.005, 0.05 + rise}, {0, 0.005, 0.05}}}}}}};
}
const Eigen::Vector3d kUp(-0.5, 0, std::sqrt(3.0) / 2);  // the incline's upward normal
/// Height of x over the incline's plane, along its normal.
double above_incline(const Eigen::Vector3d& x) { return (x - Eigen::Vector3d(0, 0, 0.05)).dot(kUp); }

}  // namespace

TEST_CASE("an inclined wall: its ghosts are the mirror images, the normal velocity reversed, on the source's side only") {
  // Reference: the mirror across the plane n.x = c is x - 2 (n.x - c) n; the image's velocity
  // is the source's with the normal component reversed (section 3, a solid wall). Tolerance:
  // round-off, 1e-12 m.
  auto b = make_boundary(incline());
  Particles p;
  const Eigen::Vector3d x(0.05, 0.0025, 0.05 + 0.05 * std::tan(M_PI / 6) + 0.001 / kUp[2]);  // 1 mm above it, vertically
  const Eigen::Vector3d u(0.3, 0.1, -0.2);
  p.add(x, x, u, Eigen::Matrix3d::Zero(), 1.6e-3);
  const auto [images, ghosts] = ghosts_of(b, p, 3.5e-3);
  int across = 0;
  for (const Ghost& g : ghosts) {
    const GhostImage& im = images[g.image];
    if (im.tag < 0) continue;  // the y faces' own images
    const Eigen::Vector3d ghost = im.position_map * x + im.position_offset_m;
    if (std::abs(ghost[1] - x[1]) > 1e-12) continue;  // composed with a front or rear image
    ++across;
    CHECK(above_incline(ghost) == doctest::Approx(-above_incline(x)).epsilon(1e-9).scale(0));
    CHECK((ghost - x).cross(kUp).norm() < 1e-12);  // along the normal
    const Eigen::Vector3d v = im.velocity_map * u;
    CHECK(v.dot(kUp) == doctest::Approx(-u.dot(kUp)).epsilon(1e-12).scale(0));
    CHECK((v - v.dot(kUp) * kUp - (u - u.dot(kUp) * kUp)).norm() < 1e-12);  // tangential part copied
    CHECK(im.exerts_wall_force);
    CHECK(b->ghost_visible(im, x, x + 0.002 * kUp));        // a particle above, on the source's side
    CHECK_FALSE(b->ghost_visible(im, x, x - 0.003 * kUp));  // one below the wall
  }
  CHECK(across == 1);
  CHECK_FALSE(b->pair_visible(x, x - 0.003 * kUp));  // the wall hides the two sides from each other
}

TEST_CASE("an inclined wall keeps every particle on its side and damps only the wall-parallel velocity") {
  // Reference: section 3's rules on a plane of any orientation: a particle that crossed is
  // put back at its mirror point with no normal velocity; within h, while |tau_tn/tau_nn| <
  // mu_w, the wall-parallel velocity is multiplied by 0.95 (tolerance: round-off).
  auto b = make_boundary(incline());
  Particles p;
  const Eigen::Vector3d on(0.05, 0.0025, 0.05 + 0.05 * std::tan(M_PI / 6));
  const Eigen::Vector3d through_before = on + 0.0005 * kUp, through_after = on - 0.0004 * kUp;
  p.add(through_after, through_before, -kUp, Eigen::Matrix3d::Zero(), 1.6e-3);
  // Resting on the wall, pressed against it (tau_nn = -1000 Pa along its normal), no shear.
  const Eigen::Matrix3d pressed = -1000 * kUp * kUp.transpose();
  const Eigen::Vector3d along(std::sqrt(3.0) / 2, 0, 0.5);  // down-slope is -along
  p.add(on + 0.001 * kUp, on + 0.001 * kUp, -0.01 * along + 0.002 * kUp, pressed, 1.6e-3);
  ParticleView view = p.view();
  const BoundaryStepReport report = b->after_step(view);
  CHECK(report.reflected == 1);
  const Eigen::Vector3d back(p.x[0][0], p.x[1][0], p.x[2][0]);
  CHECK(above_incline(back) == doctest::Approx(0.0004).epsilon(1e-9).scale(0));
  CHECK(std::abs(Eigen::Vector3d(p.v[0][0], p.v[1][0], p.v[2][0]).dot(kUp)) < 1e-12);
  CHECK(report.damped == 1);
  const Eigen::Vector3d v(p.v[0][1], p.v[1][1], p.v[2][1]);
  CHECK(v.dot(along) == doctest::Approx(-0.0095).epsilon(1e-9).scale(0));
  CHECK(v.dot(kUp) == doctest::Approx(0.002).epsilon(1e-9).scale(0));  // the normal component is left alone
}

TEST_CASE("a bed in the wedge hopper stays inside its inclined walls, and the walls and the gate carry its weight") {
  // Reference: no penetration (every particle on the inside of both walls, above the slit's
  // plane) and the balance of forces: the vertical force of the grains on the walls, the
  // inclined ones included, tends to their weight. Tolerance: 12 % after 80 ms of settling
  // (2-D, 2.5 mm). Measured: 8.4 % at 80 ms and 2.7 % at 0.2 s, where the flat bottom's bed
  // has settled within 12 ms to 0.2 %: the wedge's bed keeps compacting and creeping down its
  // walls (median speed 0.66 mm/s at 0.2 s, with the paper's wall friction or mu_w = 1 alike),
  // and the damping of settling takes the rest of its weight.
  const std::vector<std::string> overrides = {
      "dimensions=2",           "bed.counts=[40,1,33]",           "bed.spacing_m=2.5e-3",
      "run.end_time_s=0",       "run.settle.max_time_s=0.08",     "run.settle.on_timeout=continue",
      "sph.integrator=leapfrog", "sph.courant_number=0.7",        "output.snapshot_interval_s=0",
      "run.events=[]"};
  test::TempDir out("grainflow-wedge");
  Simulation simulation(resolve_case(read_case(test::source_dir() / "cases" / "hopper_wedge.json", overrides),
                                     test::registry()));
  RunOptions options;
  options.output_directory = out.path();
  REQUIRE(run(simulation, options) == exit_ok);
  const Geometry& g = simulation.geometry();
  const ParticleStore& store = simulation.solver().store();
  const auto& f = simulation.solver().fields();
  int outside = 0;
  for (std::size_t i = 0; i < store.size(); ++i) {
    const Eigen::Vector3d x(store.component(f.position, 0)[i], store.component(f.position, 1)[i],
                            store.component(f.position, 2)[i]);
    // Inside the wedge: on the slit's side of each wall, and above the slit's plane.
    for (const char* wall : {"hopper_bottom_left", "hopper_bottom_right"}) {
      const Patch& p = g.patches[std::size_t(g.find(wall))];
      const Eigen::Vector3d inside(0.05, x[1], 0.15);
      if (p.signed_distance_m(x) * p.signed_distance_m(inside) < 0) ++outside;
    }
    if (x[2] < 0.1) ++outside;
  }
  CHECK(outside == 0);
  json summary;
  std::ifstream(out.path() / "summary.json") >> summary;
  INFO("vertical wall force over weight: " << summary["force_balance"]["vertical_force_over_weight"]);
  CHECK(summary["force_balance"]["error"].get<double>() < 0.12);
}

TEST_CASE("a no-slip wall: its ghosts reverse the whole velocity and copy the stress, and nothing damps the grains") {
  // Reference: the no-slip mirror of SPH (Morris, Fox & Zhu, J. Comput. Phys. 136, 1997, with
  // the wall's velocity zero): the image of a particle at distance d moves at -u, so the
  // velocity interpolated across the wall vanishes on it and its gradient is the grains' own
  // shear; the stress is copied, so the shear traction tau_xz passes into the wall. At the
  // floor's edge with a symmetry face (x_min, its normal velocity reversed) the two maps
  // compose. Tolerance: exact (sign flips).
  const json walled = json::parse(R"({"domain": {"min_m": [0, 0, 0], "max_m": [0.1, 0.005, 0.25]},
    "faces": {"x_min": "symmetry", "x_max": "symmetry", "y_min": "symmetry", "y_max": "symmetry",
              "z_min": "wall", "z_max": "open"}})");
  auto b = make_boundary(walled, {{"friction_law", "no_slip"}});
  Particles p;
  Eigen::Matrix3d stress = -1000 * Eigen::Matrix3d::Identity();
  stress(0, 2) = stress(2, 0) = 400;
  const Eigen::Vector3d u(0.3, 0.1, -0.2);
  p.add({0.001, 0.0025, 0.001}, {0.001, 0.0025, 0.001}, u, stress, 1.6e-3);
  const auto [images, ghosts] = ghosts_of(b, p, 3e-3);
  int floor_images = 0, edge_images = 0;
  for (const Ghost& g : ghosts) {
    const GhostImage& im = images[g.image];
    const bool across_floor = im.position_map(2, 2) == -1, across_side = im.position_map(0, 0) == -1;
    if (!across_floor || im.position_map(1, 1) == -1) continue;  // the y faces' images are not this test's
    const Eigen::Vector3d v = im.velocity_map * u;
    if (across_side) {
      ++edge_images;
      CHECK(v == Eigen::Vector3d(u[0], -u[1], -u[2]));  // the floor's -u, then the side's x reversed
    } else {
      ++floor_images;
      CHECK(v == Eigen::Vector3d(-u));
      CHECK_FALSE(im.mirror_stress);
    }
  }
  CHECK(floor_images == 1);
  CHECK(edge_images == 1);
  // Mirrored ghost stress would carry no shear into the wall: refused, naming the key.
  CHECK_THROWS_WITH(make_boundary(walled, {{"friction_law", "no_slip"}, {"ghost_stress", "mirror"}}),
                    doctest::Contains("no_slip"));
  ParticleView view = p.view_pushed_up(9.81, 1e-4);
  CHECK(b->after_step(view).damped == 0);
  CHECK(p.v[0][0] == u[0]);
}

TEST_CASE("ghost_stress extrapolated: a wall's mirror images continue its traction, a plane of symmetry's do not") {
  // Reference: GhostImage::extrapolate_traction (Adami, Hu & Adams 2012) applies to a wall's
  // ghosts that copy the stress; those that mirror it (a plane of symmetry, here composed
  // with the floor at the edge) keep the mirror. Tolerance: exact (flags).
  const json walled = json::parse(R"({"domain": {"min_m": [0, 0, 0], "max_m": [0.1, 0.005, 0.25]},
    "faces": {"x_min": "symmetry", "x_max": "symmetry", "y_min": "symmetry", "y_max": "symmetry",
              "z_min": "wall", "z_max": "open"}})");
  Particles p;
  p.add({0.001, 0.0025, 0.001}, {0.001, 0.0025, 0.001}, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero(), 1.6e-3);
  for (const std::string law : {"no_slip", "paper"}) {
    CAPTURE(law);
    auto b = make_boundary(walled, {{"friction_law", law}, {"ghost_stress", "extrapolated"}});
    const auto [images, ghosts] = ghosts_of(b, p, 3e-3);
    int floor_images = 0;
    for (const Ghost& g : ghosts) {
      const GhostImage& im = images[g.image];
      const bool floor_only = im.position_map(2, 2) == -1 && im.position_map(0, 0) == 1 && im.position_map(1, 1) == 1;
      CHECK(im.extrapolate_traction == floor_only);
      floor_images += floor_only;
    }
    CHECK(floor_images == 1);
  }
  auto copying = make_boundary(walled, {{"friction_law", "no_slip"}});
  const auto [images, ghosts] = ghosts_of(copying, p, 3e-3);
  for (const GhostImage& im : images) CHECK_FALSE(im.extrapolate_traction);
}

TEST_CASE("over a no-slip floor, a block sliding as one does not change its density (Eq 16 sees the image's velocity)") {
  // Reference: a rigid translation u = (U, 0, 0) parallel to an impermeable wall has
  // div u = 0, so Eq 16's d rho/dt is 0 for every particle, whatever the wall's friction.
  // The no-slip ghosts move at -U for the stress; were Eq 16 to see that velocity, the jump
  // of 2U across the wall would, on a disordered row, give the floor's particles a density
  // rate of order rho U / h. Disordered lattice (positions moved by up to 0.2 of the spacing,
  // a fixed pseudo-random sequence), U = 0.1 m/s; tolerance 1e-9 of rho_b U / h (round-off).
  const json c = {
      {"dimensions", 2},
      {"gravity_m_per_s2", {0, 0, 0}},
      {"geometry",
       {{"domain", {{"min_m", {0, 0, 0}}, {"max_m", {0.016, 0.005, 0.02}}}},
        {"faces", {{"x_min", "periodic"}, {"x_max", "periodic"}, {"z_min", "wall"}, {"z_max", "open"}}}}},
      {"bed", {{"min_m", {0, 0, 0}}, {"counts", {16, 1, 6}}, {"spacing_m", 1e-3}}},
      {"constitutive", {{"model", "mu_i"}}},
      {"boundary", {{"model", "mirror_walls"}, {"parameters", {{"friction_law", "no_slip"}}}}}};
  Simulation simulation(test::resolve(c));
  SphSolver& solver = simulation.solver();
  ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  std::uint32_t state = 12345;
  const auto jitter = [&] {
    state = state * 1664525u + 1013904223u;  // Numerical Recipes' linear congruential generator
    return 0.2e-3 * (double(state) / 4294967296.0 - 0.5) * 2;
  };
  const double U = 0.1;
  for (std::size_t i = 0; i < store.size(); ++i) {
    store.component(f.position, 0)[i] += jitter();
    store.component(f.position, 2)[i] = std::max(0.05e-3, store.component(f.position, 2)[i] + jitter());
    store.component(f.velocity, 0)[i] = U;
  }
  solver.refresh_pair_points();
  solver.evaluate_current_state();
  const double scale = 1500 * U / 1e-3;
  double largest = 0;
  for (const double rate : solver.density_rate_kg_per_m3_s()) largest = std::max(largest, std::abs(rate));
  CHECK(largest < 1e-9 * scale);
}
