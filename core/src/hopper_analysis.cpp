#include "hopper_analysis.hpp"

#include "surface.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

namespace grainflow {

using nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(); }

/// Height of the free surface over x (the top of x's column); -inf where the column is empty.
double surface_height(const SurfaceProfile& profile, double x, double column_width_m) {
  for (std::size_t k = 0; k < profile.x_m.size(); ++k)
    if (std::abs(profile.x_m[k] - x) <= 0.5 * column_width_m) return profile.top_m[k];
  return -std::numeric_limits<double>::infinity();
}

double speed_squared(const ParticleStore& store, const SphSolver::Fields& f, std::size_t i) {
  double s2 = 0;
  for (int a = 0; a < 3; ++a) s2 += std::pow(store.component(f.velocity, a)[i], 2);
  return s2;
}

}  // namespace

HopperAnalysis::HopperAnalysis(const json& c, double particle_mass_kg, double particle_density_kg_per_m3,
                               double lattice_spacing_m, const Eigen::Vector3d& domain_min_m,
                               const Eigen::Vector3d& domain_max_m)
    : m0_(particle_mass_kg), rho_p_(particle_density_kg_per_m3), h0_(lattice_spacing_m), lower_(domain_min_m),
      upper_(domain_max_m) {
  const json& outlet = c.at("outlet");
  plane_z_ = outlet.at("min_m")[2];
  outlet_x0_ = outlet.at("min_m")[0];
  outlet_x1_ = outlet.at("max_m")[0];
  outlet_y0_ = outlet.at("min_m")[1];
  outlet_y1_ = outlet.at("max_m")[1];
  window_s_ = c.at("flow_rate_window_s");
  probe_cell_m_ = c.at("probe_cell_m");
  quasi_static_speed_ = c.at("quasi_static_speed_m_per_s");
  column_width_m_ = c.at("surface_column_width_m");
  settled_speed_ = c.at("settled_speed_m_per_s");
  stress_ratio_time_s_ = c.at("stress_ratio_time_s");
  fraction_time_s_ = c.at("discharged_fraction_time_s");
  mean_from_s_ = c.at("mean_flow_rate_window_s")[0];
  mean_to_s_ = c.at("mean_flow_rate_window_s")[1];
  stream_depths_m_ = c.at("stream_depths_below_outlet_m").get<std::vector<double>>();
  stream_width_sums_m_.assign(stream_depths_m_.size(), 0.0);
  stream_threshold_ = c.at("stream_packing_threshold");
  stream_min_fall_speed_m_per_s_ = c.at("stream_min_fall_speed_m_per_s");
  interaction_x0_ = c.at("interaction_region_x_m")[0];
  interaction_x1_ = c.at("interaction_region_x_m")[1];
  interaction_height_m_ = c.at("interaction_height_above_outlet_m");
  interaction_time_s_ = c.at("interaction_time_s");
  gravity_m_per_s2_ = c.at("gravity_m_per_s2");
  vacuum_reference_ = c.at("vacuum_reference");
}

std::vector<std::string> HopperAnalysis::columns(bool with_air) {
  std::vector<std::string> names = {"discharged_mass_kg", "flow_rate_kg_per_s", "mass_hopper_kg", "mass_bin_kg",
                                    "outlet_centre_velocity_z_m_per_s", "hopper_surface_angle_deg"};
  if (with_air) names.emplace_back("interaction_over_gravity");
  return names;
}

double HopperAnalysis::interaction_over_gravity(const GrainAirExchange& air) const {
  // Section 5.2: S_pz, the air's force on the grains per unit volume, over the gravity term
  // rho_b g, in the cells of the layer interaction_height above the outlet between
  // interaction_region_x: the sum of one over the sum of the other.
  const AirGrid& g = air.grid();
  const double dx = g.cell_size_m;
  const int k = int(std::floor((plane_z_ + interaction_height_m_ - g.origin_m[2]) / dx));
  if (k < 0 || k >= g.cells[2]) return kNaN;
  const auto drag = air.air().drag_on_grains_N_per_m3();
  const auto solid = air.solid_fraction();
  double force = 0, weight = 0;
  for (int j = 0; j < g.cells[1]; ++j)
    for (int i = 0; i < g.cells[0]; ++i) {
      const double x = g.origin_m[0] + (i + 0.5) * dx;
      if (x < interaction_x0_ || x > interaction_x1_) continue;
      const std::size_t c = (std::size_t(k) * g.cells[1] + j) * g.cells[0] + i;
      force += drag[2][c];
      weight += solid[c] * rho_p_ * gravity_m_per_s2_;
    }
  return weight > 0 ? force / weight : kNaN;
}

void HopperAnalysis::measure_stream(const ParticleSampler& sampler) {
  // The width of the falling stream at each depth below the outlet: the length along x, in
  // the y mid-plane, where the sampled packing fraction exceeds the threshold and the grains
  // fall (the pile in the bin, at rest, is not stream).
  const double step = 0.25e-3, y = 0.5 * (outlet_y0_ + outlet_y1_);
  for (std::size_t d = 0; d < stream_depths_m_.size(); ++d) {
    double width = 0;
    for (double x = lower_[0] + 0.5 * step; x < upper_[0]; x += step) {
      const ParticleSampler::Sample s = sampler.at({x, y, plane_z_ - stream_depths_m_[d]});
      if (s.packing_fraction > stream_threshold_ && s.velocity_m_per_s[2] < -stream_min_fall_speed_m_per_s_)
        width += step;
    }
    stream_width_sums_m_[d] += width;
  }
  ++stream_samples_;
}

double HopperAnalysis::mass_above(const SphSolver& solver) const {
  const ParticleStore& store = solver.store();
  const double* z = store.component(solver.fields().position, 2);
  std::size_t above = 0;
  for (std::size_t i = 0; i < store.size(); ++i) above += z[i] > plane_z_ ? 1 : 0;
  return m0_ * double(above);
}

void HopperAnalysis::start(const SphSolver& solver) {
  initial_hopper_mass_kg_ = mass_above(solver);
  history_.clear();
  history_.emplace_back(solver.time_s(), 0.0);
}

void HopperAnalysis::after_step(SphSolver& solver) {
  const ParticleView v = solver.particle_view();
  long long net = 0;
#pragma omp parallel for schedule(static) reduction(+ : net)
  for (std::size_t i = 0; i < v.count; ++i) {
    const double before = v.previous_position_m[2][i] - plane_z_, after = v.position_m[2][i] - plane_z_;
    if ((before > 0) == (after > 0)) continue;
    // Where the step crossed the plane: inside the outlet, it counts.
    const double t = before / (before - after);
    const double x = v.previous_position_m[0][i] + t * (v.position_m[0][i] - v.previous_position_m[0][i]);
    const double y = v.previous_position_m[1][i] + t * (v.position_m[1][i] - v.previous_position_m[1][i]);
    if (x < outlet_x0_ || x > outlet_x1_ || y < outlet_y0_ || y > outlet_y1_) continue;
    net += before > 0 ? 1 : -1;
  }
  crossings_ += net;
  const double t = solver.time_s();
  if (!discharged_at_fraction_time_ && t >= fraction_time_s_) discharged_at_fraction_time_ = discharged_mass_kg();
  if (!discharged_at_mean_from_ && t >= mean_from_s_) discharged_at_mean_from_ = discharged_mass_kg();
  if (!discharged_at_mean_to_ && t >= mean_to_s_) discharged_at_mean_to_ = discharged_mass_kg();
  if (stress_ratio_at_time_.is_null() && t >= stress_ratio_time_s_) {
    stress_ratio_at_time_ = stress_ratio(solver);
    stress_ratio_at_time_["time_s"] = t;
  }
}

std::vector<double> HopperAnalysis::row(const SphSolver& solver, const ParticleSampler& sampler,
                                        const GrainAirExchange* air) {
  const double t = solver.time_s(), discharged = discharged_mass_kg();
  if (t >= mean_from_s_ && t <= mean_to_s_) measure_stream(sampler);
  history_.emplace_back(t, discharged);
  // Q over the last window, as the paper's load cell (10 ms sampling): what came through
  // since t - window, from the discharged mass interpolated at t - window (0 before t = 0).
  while (history_.size() > 2 && history_[1].first <= t - window_s_) history_.pop_front();
  double before = 0;
  const double from = t - window_s_;
  if (history_.front().first <= from) {
    const auto& [t0, m0] = history_[0];
    const auto& [t1, m1] = history_[1];
    before = t1 > t0 ? m0 + (m1 - m0) * (from - t0) / (t1 - t0) : m0;
  }
  const double flow = (discharged - before) / window_s_;
  if (flow > peak_flow_) {
    peak_flow_ = flow;
    peak_time_ = t;
  }
  const double above = mass_above(solver);
  // Fig. 7: the vertical grain velocity in the air cell just above the outlet's centre.
  const Eigen::Vector3d probe(0.5 * (outlet_x0_ + outlet_x1_), 0.5 * (outlet_y0_ + outlet_y1_),
                              plane_z_ + 0.5 * probe_cell_m_);
  const auto s = sampler.at(probe);
  const double probe_velocity = s.weight > 0 ? s.velocity_m_per_s[2] : 0.0;
  std::vector<double> values = {discharged, flow, above, solver.total_mass_kg() - above, probe_velocity,
                                hopper_surface_angle_deg(solver)};
  if (air) {
    const double interaction = interaction_over_gravity(*air);
    if (!interaction_at_time_ && t >= interaction_time_s_) interaction_at_time_ = interaction;
    values.push_back(interaction);
  }
  return values;
}

SurfaceProfile HopperAnalysis::surface(const SphSolver& solver, bool hopper) const {
  const ParticleStore& store = solver.store();
  const std::size_t n = store.size();
  return surface_profile({store.component(solver.fields().position, 0), n},
                         {store.component(solver.fields().position, 2), n}, lower_[0], upper_[0],
                         hopper ? plane_z_ : lower_[2], hopper ? upper_[2] : plane_z_, column_width_m_);
}

double HopperAnalysis::hopper_surface_angle_deg(const SphSolver& solver) const {
  return flank_angles(surface(solver, true), 0.5 * (outlet_x0_ + outlet_x1_)).mean_deg();
}

json HopperAnalysis::stress_ratio(const SphSolver& solver) const {
  // Quasi-static zones: hopper particles beside the outlet (more than 5 mm from its edges),
  // slower than quasi_static_speed, at least two lattice spacings above the bottom and
  // below the free surface of their column. Ratio of the sums of tau_xx and tau_zz; the
  // same over every particle, hopper and bin (the paper's "roughly two thirds" is said of
  // the whole field of Fig. 9, section 5.1).
  const ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  const std::size_t n = store.size();
  const double* x = store.component(f.position, 0);
  const double* z = store.component(f.position, 2);
  const auto profile = surface(solver, true);
  const double* tau_xx = store.component(f.stress, 0);
  const double* tau_zz = store.component(f.stress, 2);
  double sxx = 0, szz = 0, field_xx = 0, field_zz = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    field_xx += tau_xx[i];
    field_zz += tau_zz[i];
    if (z[i] < plane_z_ + 2 * h0_ || (x[i] > outlet_x0_ - 0.005 && x[i] < outlet_x1_ + 0.005)) continue;
    if (speed_squared(store, f, i) >= quasi_static_speed_ * quasi_static_speed_) continue;
    if (z[i] > surface_height(profile, x[i], column_width_m_) - 2 * h0_) continue;
    sxx += tau_xx[i];
    szz += tau_zz[i];
    ++count;
  }
  return {{"horizontal_over_vertical", count > 0 && szz != 0 ? json(sxx / szz) : json()},
          {"particles", count},
          {"whole_field_horizontal_over_vertical", field_zz != 0 ? json(field_xx / field_zz) : json()}};
}

json HopperAnalysis::interior_speed(const SphSolver& solver) const {
  // Speeds away from free surfaces (section 5.1: below 400 um/s at t = 1 s "except on the
  // free surfaces and in the small flows from the hopper outlet"): particles at packing
  // above 0.5 and at least three lattice spacings below the surface of their column.
  const ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  const std::size_t n = store.size();
  const double* x = store.component(f.position, 0);
  const double* z = store.component(f.position, 2);
  const double* rho = store.component(f.bulk_density, 0);
  const auto hopper = surface(solver, true), bin = surface(solver, false);
  double max_speed = 0;
  std::size_t count = 0, above = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (rho[i] < 0.5 * rho_p_) continue;
    if (z[i] > surface_height(z[i] > plane_z_ ? hopper : bin, x[i], column_width_m_) - 3 * h0_) continue;
    const double speed2 = speed_squared(store, f, i);
    max_speed = std::max(max_speed, std::sqrt(speed2));
    above += speed2 > settled_speed_ * settled_speed_ ? 1 : 0;
    ++count;
  }
  return {{"max_m_per_s", max_speed}, {"particles", count}, {"faster_than_settled_speed", above},
          {"settled_speed_m_per_s", settled_speed_}};
}

json HopperAnalysis::summary(const SphSolver& solver) const {
  const double centre = 0.5 * (outlet_x0_ + outlet_x1_);
  const auto bin = flank_angles(surface(solver, false), centre);
  const auto hopper = flank_angles(surface(solver, true), centre);
  const double above = mass_above(solver);
  json s;
  s["angle_of_repose_bin_deg"] = {{"mean", number_or_null(bin.mean_deg())},
                                  {"left", number_or_null(bin.left_deg)},
                                  {"right", number_or_null(bin.right_deg)}};
  s["angle_of_repose_hopper_deg"] = {{"mean", number_or_null(hopper.mean_deg())},
                                     {"left", number_or_null(hopper.left_deg)},
                                     {"right", number_or_null(hopper.right_deg)}};
  s["initial_hopper_mass_kg"] = initial_hopper_mass_kg_;
  s["discharged_mass_kg"] = discharged_mass_kg();
  s["discharged_fraction"] = initial_hopper_mass_kg_ > 0 ? discharged_mass_kg() / initial_hopper_mass_kg_ : 0.0;
  s["discharged_fraction_at"] = {
      {"time_s", fraction_time_s_},
      {"fraction", discharged_at_fraction_time_ && initial_hopper_mass_kg_ > 0
                       ? json(*discharged_at_fraction_time_ / initial_hopper_mass_kg_)
                       : json()}};
  s["peak_flow_rate_kg_per_s"] = peak_flow_;
  s["peak_flow_rate_time_s"] = peak_time_;
  s["mean_flow_rate_kg_per_s"] = {
      {"from_s", mean_from_s_},
      {"to_s", mean_to_s_},
      {"value", discharged_at_mean_from_ && discharged_at_mean_to_
                    ? json((*discharged_at_mean_to_ - *discharged_at_mean_from_) / (mean_to_s_ - mean_from_s_))
                    : json()}};
  s["stress_ratio_quasi_static"] = {{"at_time", stress_ratio_at_time_}, {"at_end", stress_ratio(solver)}};
  json widths = json::array();
  for (std::size_t d = 0; d < stream_depths_m_.size(); ++d)
    widths.push_back({{"depth_below_outlet_m", stream_depths_m_[d]},
                      {"width_m", stream_samples_ > 0 ? json(stream_width_sums_m_[d] / stream_samples_) : json()}});
  s["stream_width"] = {{"from_s", mean_from_s_}, {"to_s", mean_to_s_}, {"samples", stream_samples_}, {"at", widths}};
  if (interaction_at_time_)
    s["interaction_over_gravity"] = {{"time_s", interaction_time_s_}, {"value", number_or_null(*interaction_at_time_)}};
  if (!vacuum_reference_.empty()) {
    // The vacuum run from the same settled bed: its peak flow rate over this one's.
    // A missing or unreadable file is reported in the summary, not thrown: the run's own
    // results stand without the comparison.
    std::ifstream file(std::filesystem::path(vacuum_reference_) / "summary.json");
    const json vacuum = file ? json::parse(file, nullptr, /*allow_exceptions=*/false) : json();
    if (vacuum.is_object() && vacuum.contains("hopper")) {
      const double peak = vacuum["hopper"]["peak_flow_rate_kg_per_s"];
      s["vacuum_reference"] = {{"folder", vacuum_reference_},
                               {"peak_flow_rate_kg_per_s", peak},
                               {"peak_flow_rate_time_s", vacuum["hopper"]["peak_flow_rate_time_s"]},
                               {"peak_flow_rate_vacuum_over_this", peak_flow_ > 0 ? json(peak / peak_flow_) : json()}};
    } else {
      s["vacuum_reference"] = {{"folder", vacuum_reference_}, {"error", "no hopper summary.json there"}};
    }
  }
  s["interior_speed_at_end"] = interior_speed(solver);
  // Grains leave the hopper through the outlet and nowhere else: the bin gains exactly what
  // crossed the outlet plane inside the outlet.
  s["mass_conservation"] = {{"hopper_loss_kg", initial_hopper_mass_kg_ - above},
                            {"discharged_kg", discharged_mass_kg()},
                            {"total_kg", solver.total_mass_kg()}};
  return s;
}

json HopperAnalysis::state() const {
  json s = {{"crossings", crossings_},
            {"stream_width_sums_m", stream_width_sums_m_},
            {"stream_samples", stream_samples_},
            {"initial_hopper_mass_kg", initial_hopper_mass_kg_},
            {"history", history_},
            {"peak_flow", peak_flow_},
            {"peak_time", peak_time_},
            {"stress_ratio_at_time", stress_ratio_at_time_}};
  if (discharged_at_fraction_time_) s["discharged_at_fraction_time"] = *discharged_at_fraction_time_;
  if (discharged_at_mean_from_) s["discharged_at_mean_from"] = *discharged_at_mean_from_;
  if (discharged_at_mean_to_) s["discharged_at_mean_to"] = *discharged_at_mean_to_;
  if (interaction_at_time_) s["interaction_at_time"] = *interaction_at_time_;
  return s;
}

void HopperAnalysis::restore(const json& s) {
  crossings_ = s.at("crossings");
  stream_width_sums_m_ = s.value("stream_width_sums_m", std::vector<double>(stream_depths_m_.size(), 0.0));
  stream_samples_ = s.value("stream_samples", 0);
  initial_hopper_mass_kg_ = s.at("initial_hopper_mass_kg");
  history_.clear();
  for (const auto& h : s.at("history")) history_.emplace_back(h[0].get<double>(), h[1].get<double>());
  peak_flow_ = s.at("peak_flow");
  peak_time_ = s.at("peak_time");
  stress_ratio_at_time_ = s.at("stress_ratio_at_time");
  if (s.contains("discharged_at_fraction_time")) discharged_at_fraction_time_ = s["discharged_at_fraction_time"].get<double>();
  if (s.contains("discharged_at_mean_from")) discharged_at_mean_from_ = s["discharged_at_mean_from"].get<double>();
  if (s.contains("discharged_at_mean_to")) discharged_at_mean_to_ = s["discharged_at_mean_to"].get<double>();
  if (s.contains("interaction_at_time")) interaction_at_time_ = s["interaction_at_time"].get<double>();
}

}  // namespace grainflow
