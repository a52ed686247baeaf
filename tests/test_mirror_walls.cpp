// The mirror_walls boundary: ghosts, plates, wall friction and no penetration.
#include "run.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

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
  std::vector<GhostImage> images;
  std::vector<Ghost> ghosts;
  b->make_ghosts(p.view(), 3.5e-3, images, ghosts);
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
