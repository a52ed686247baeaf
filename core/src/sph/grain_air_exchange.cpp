#include "grain_air_exchange.hpp"

#include "ordered_lists.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace grainflow {

namespace {

/// The densest packing the drag laws are used at (Eq 21: valid for packing below 0.74).
constexpr double kMinVoidFraction = 0.26;

}  // namespace

GrainAirExchange::GrainAirExchange(AirSolver& air, const DragLaw& drag, const Boundary& boundary,
                                   const ModelContext& context)
    : air_(air), drag_(drag), boundary_(boundary), context_(context), grid_(air.grid()), kernel_(context.dimensions) {
  cells_ = std::size_t(grid_.cells[0]) * grid_.cells[1] * grid_.cells[2];
  for (auto* v : {&solid_fraction_, &void_fraction_, &previous_void_fraction_, &void_fraction_rate_, &beta_})
    v->assign(cells_, 0.0);
  for (auto& v : grain_velocity_) v.assign(cells_, 0.0);
  std::fill(void_fraction_.begin(), void_fraction_.end(), 1.0);
}

void GrainAirExchange::deposit(const SphSolver& solver) {
  const ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  // Each particle's cells within its support 2h, their kernel weights normalised to one.
  const bool plates = boundary_.filters_pairs();
  lowest_cell_.resize(store.size());
  highest_cell_.resize(store.size());
  build_ordered_lists(store.size(), thread_weights_, weight_offsets_, weights_,
                      [&](std::size_t i, std::vector<Weight>& list) {
                        const Eigen::Vector3d x(store.component(f.position, 0)[i], store.component(f.position, 1)[i],
                                                store.component(f.position, 2)[i]);
                        const std::size_t first = list.size();
                        append_cell_weights(x, store.component(f.smoothing_length, 0)[i], plates, list);
                        const auto [lowest, highest] = std::minmax_element(
                            list.begin() + std::ptrdiff_t(first), list.end(),
                            [](const Weight& a, const Weight& b) { return a.cell < b.cell; });
                        lowest_cell_[i] = lowest->cell;
                        highest_cell_[i] = highest->cell;
                      });
  sum_solid_fraction_and_grain_velocity(solver);
}

/// Appends the cells within 2h of a particle at x with their kernel weights, normalised to
/// one; with `plates` (walls inside the domain), cells beyond a plate from the particle are
/// left out.
void GrainAirExchange::append_cell_weights(const Eigen::Vector3d& x, double h, bool plates,
                                           std::vector<Weight>& list) const {
  const double dx = grid_.cell_size_m;
  const int nx = grid_.cells[0], ny = grid_.cells[1], nz = grid_.cells[2];
  const bool plane = context_.dimensions == 2;
  // Squared distances to the cell centres along each axis, kept per thread between calls.
  static thread_local std::array<std::vector<double>, 3> offset2;
  const double reach = 2.0 * h;
  const bool near_plate = plates && boundary_.near_interior_wall(x, reach);
  std::array<int, 3> lo{}, hi{};
  for (int a = 0; a < 3; ++a) {
    lo[a] = int(std::floor((x[a] - reach - grid_.origin_m[a]) / dx));
    hi[a] = int(std::floor((x[a] + reach - grid_.origin_m[a]) / dx));
    if (!grid_.periodic[a]) {
      lo[a] = std::max(lo[a], 0);
      hi[a] = std::min(hi[a], grid_.cells[a] - 1);
    }
    if (plane && a == 1) {  // 2-D: the particle stands for the whole depth, every cell along y alike
      lo[a] = 0;
      hi[a] = grid_.cells[a] - 1;
    }
    offset2[a].resize(std::size_t(std::max(0, hi[a] - lo[a] + 1)));
    for (int c = lo[a]; c <= hi[a]; ++c)
      offset2[a][std::size_t(c - lo[a])] =
          plane && a == 1 ? 0.0 : std::pow(grid_.origin_m[a] + (c + 0.5) * dx - x[a], 2);
  }
  const std::size_t first = list.size();
  double total = 0;
  for (int k = lo[2]; k <= hi[2]; ++k)
    for (int j = lo[1]; j <= hi[1]; ++j) {
      const double r2_kj = offset2[2][std::size_t(k - lo[2])] + offset2[1][std::size_t(j - lo[1])];
      if (r2_kj >= reach * reach) continue;
      for (int c = lo[0]; c <= hi[0]; ++c) {
        const double r2 = r2_kj + offset2[0][std::size_t(c - lo[0])];
        if (r2 >= reach * reach) continue;
        const double w = kernel_.value(std::sqrt(r2), h);
        if (w <= 0) continue;
        if (near_plate) {
          const Eigen::Vector3d centre(grid_.origin_m[0] + (c + 0.5) * dx, grid_.origin_m[1] + (j + 0.5) * dx,
                                       grid_.origin_m[2] + (k + 0.5) * dx);
          if (!boundary_.pair_visible(x, centre)) continue;
        }
        const int ci = ((c % nx) + nx) % nx, cj = ((j % ny) + ny) % ny, ck = ((k % nz) + nz) % nz;
        list.push_back({std::uint32_t((std::size_t(ck) * ny + cj) * nx + ci), w});
        total += w;
      }
    }
  if (total > 0) {
    for (std::size_t k = first; k < list.size(); ++k) list[k].weight /= total;
  } else {  // no cell centre within reach: all of it in the cell that holds the particle
    std::array<int, 3> c{};
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(int(std::floor((x[a] - grid_.origin_m[a]) / dx)), 0, grid_.cells[a] - 1);
    list.push_back({std::uint32_t((std::size_t(c[2]) * ny + c[1]) * nx + c[0]), 1.0});
  }
}

void GrainAirExchange::sum_solid_fraction_and_grain_velocity(const SphSolver& solver) {
  // Solid volume and grain momentum per cell, each cell's sum in particle order whatever the
  // number of threads: each thread goes through the particles in order and sums the weights
  // of its own range of cells, split where the weights are halved (the particles are sorted
  // by position, so that is near the cells' middle), passing over the particles none of whose
  // cells is in its range (append_cell_weights() gives every particle one cell at least).
  const ParticleStore& store = solver.store();
  const auto& f = solver.fields();
  const std::size_t n = store.size();
  const double dx = grid_.cell_size_m;
  const double grain_volume = solver.settings().particle_mass_kg / context_.particle_density_kg_per_m3;
  const double cell_volume = dx * dx * dx;
  std::fill(solid_fraction_.begin(), solid_fraction_.end(), 0.0);
  for (auto& v : grain_velocity_) std::fill(v.begin(), v.end(), 0.0);
  const double* velocity[3] = {store.component(f.velocity, 0), store.component(f.velocity, 1),
                               store.component(f.velocity, 2)};
#pragma omp parallel
  {
    const std::size_t t = std::size_t(omp_get_thread_num()), T = std::size_t(omp_get_num_threads());
    const auto split = [&](std::size_t part) {  // non-decreasing in part, whatever the weights' order
      std::uint32_t cell = 0;
      for (std::size_t p = 1; p <= part; ++p)
        cell = p == T || weights_.empty() ? std::uint32_t(cells_)
                                          : std::max(cell, weights_[weights_.size() * p / T].cell);
      return cell;
    };
    const std::uint32_t first = split(t), last = split(t + 1);
    for (std::size_t i = 0; i < n; ++i) {
      if (highest_cell_[i] < first || lowest_cell_[i] >= last) continue;  // none of this thread's cells
      for (std::uint32_t k = weight_offsets_[i]; k < weight_offsets_[i + 1]; ++k) {
        const Weight& w = weights_[k];
        if (w.cell < first || w.cell >= last) continue;
        solid_fraction_[w.cell] += grain_volume * w.weight / cell_volume;
        for (int a = 0; a < 3; ++a) grain_velocity_[a][w.cell] += grain_volume * w.weight * velocity[a][i] / cell_volume;
      }
    }
  }
  // On many ranks every rank holds the whole grid and has deposited its own particles: the
  // cells' sums over ranks are the grains' (each rank then advances the same air).
  const Communicator& ranks = solver.communicator();
  ranks.sum(solid_fraction_);
  for (auto& v : grain_velocity_) ranks.sum(v);
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < cells_; ++c) {
    const double solid = solid_fraction_[c];
    for (int a = 0; a < 3; ++a) grain_velocity_[a][c] = solid > 0 ? grain_velocity_[a][c] / solid : 0.0;
    void_fraction_[c] = std::max(kMinVoidFraction, 1.0 - solid);
  }
}

void GrainAirExchange::exchange(SphSolver& solver, ParticleStore::FieldId air_acceleration) {
  const double t = solver.time_s();
  const double wall_start = omp_get_wtime();
  previous_void_fraction_ = void_fraction_;
  deposit(solver);
  const double since = t - previous_time_s_;
  for (std::size_t c = 0; c < cells_; ++c)
    void_fraction_rate_[c] = previous_time_s_ >= 0 && since > 0 ? (void_fraction_[c] - previous_void_fraction_[c]) / since : 0.0;

  evaluate_exchange_coefficients();

  const double dt = air_.max_time_step_s();
  AirCoupling coupling;
  coupling.void_fraction = void_fraction_;
  coupling.void_fraction_rate_per_s = void_fraction_rate_;
  for (int a = 0; a < 3; ++a) coupling.grain_velocity_m_per_s[a] = grain_velocity_[a];
  coupling.exchange_coefficient_kg_per_m3_s = beta_;
  const double wall_deposited = omp_get_wtime();
  air_.advance(dt, coupling);
  const double wall_solved = omp_get_wtime();
  apply_to_grains(solver, air_acceleration);

  previous_time_s_ = t;
  next_time_s_ = t + dt;
  last_dt_s_ = dt;
  ++air_steps_;

  const AirStepReport report = air_.last_step();
  ++totals_.exchanges;
  totals_.simulated_s += dt;
  totals_.pressure_iterations += std::uint64_t(report.pressure_iterations);
  totals_.max_pressure_iterations = std::max(totals_.max_pressure_iterations, report.pressure_iterations);
  totals_.max_pressure_residual = std::max(totals_.max_pressure_residual, report.pressure_residual);
  totals_.deposit_wall_s += wall_deposited - wall_start;
  totals_.air_solve_wall_s += wall_solved - wall_deposited;
  totals_.grid_to_grains_wall_s += omp_get_wtime() - wall_solved;
}

/// The drag law per cell (Eq 20-21 or the law chosen), with the air's velocity of the last step.
void GrainAirExchange::evaluate_exchange_coefficients() {
  const auto air_velocity = air_.velocity_m_per_s();
  const auto pressure = air_.pressure_Pa();
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < cells_; ++c) {
    if (solid_fraction_[c] <= 0) {
      beta_[c] = 0;
      continue;
    }
    double slip2 = 0;
    for (int a = 0; a < 3; ++a) slip2 += std::pow(air_velocity[a][c] - grain_velocity_[a][c], 2);
    DragState state;
    state.slip_speed_m_per_s = std::sqrt(slip2);
    state.void_fraction = void_fraction_[c];
    state.gas_pressure_Pa = std::max(0.01 * air_.ambient_pressure_Pa(), air_.ambient_pressure_Pa() + pressure[c]);
    state.gas_density_kg_per_m3 = air_.gas_density_kg_per_m3();
    state.gas_viscosity_Pa_s = air_.gas_viscosity_Pa_s();
    state.particle_diameter_m = context_.particle_diameter_m;
    beta_[c] = drag_.exchange_coefficient_kg_per_m3_s(state);
  }
}

/// The drag on the grains in each cell, shared among them by their volume there, and the
/// pressure gradient at each grain: the air's acceleration of every particle (Eq 17).
void GrainAirExchange::apply_to_grains(SphSolver& solver, ParticleStore::FieldId air_acceleration) {
  const auto drag = air_.drag_on_grains_N_per_m3();
  const auto gradient = air_.pressure_gradient_Pa_per_m();
  const double cell_volume = std::pow(grid_.cell_size_m, 3);
  const double grain_volume = solver.settings().particle_mass_kg / context_.particle_density_kg_per_m3;
  const double m0 = solver.settings().particle_mass_kg, rho_p = context_.particle_density_kg_per_m3;
  ParticleStore& store = solver.store();
  const std::size_t n = store.size();
  std::vector<double> fx(n), fy(n), fz(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    double force[3] = {0, 0, 0}, grad[3] = {0, 0, 0};
    for (std::uint32_t k = weight_offsets_[i]; k < weight_offsets_[i + 1]; ++k) {
      const Weight& w = weights_[k];
      // This grain's share of the cell's drag: its volume there over all the grain volume there.
      const double share = grain_volume * w.weight / (solid_fraction_[w.cell] * cell_volume);
      for (int a = 0; a < 3; ++a) {
        force[a] += share * drag[a][w.cell] * cell_volume;
        grad[a] += w.weight * gradient[a][w.cell];
      }
    }
    fx[i] = force[0];
    fy[i] = force[1];
    fz[i] = force[2];
    for (int a = 0; a < 3; ++a) store.column(air_acceleration, a)[i] = force[a] / m0 - grad[a] / rho_p;
  }
  force_on_grains_N_.setZero();
  for (std::size_t i = 0; i < n; ++i) force_on_grains_N_ += Eigen::Vector3d(fx[i], fy[i], fz[i]);
  solver.communicator().sum(std::span<double>(force_on_grains_N_.data(), 3));  // this rank's grains, then all
  force_on_air_N_.setZero();
  for (std::size_t c = 0; c < cells_; ++c)
    for (int a = 0; a < 3; ++a) force_on_air_N_[a] -= drag[a][c] * cell_volume;
}

std::vector<double> GrainAirExchange::save_state() const {
  // An air that has not stepped has no state yet (its fields are made by the first step):
  // a run continued from here starts the air as a straight run does at t = 0.
  if (air_steps_ == 0) return {};
  std::vector<double> state = {next_time_s_, previous_time_s_, last_dt_s_, double(air_steps_)};
  state.insert(state.end(), void_fraction_.begin(), void_fraction_.end());
  const auto air = air_.save_state();
  state.insert(state.end(), air.begin(), air.end());
  return state;
}

void GrainAirExchange::restore_state(std::span<const double> state) {
  if (state.size() < 4 + cells_)
    throw std::invalid_argument("the checkpoint's air state does not fit this case's air grid");
  next_time_s_ = state[0];
  previous_time_s_ = state[1];
  last_dt_s_ = state[2];
  air_steps_ = std::uint64_t(state[3]);
  std::copy(state.begin() + 4, state.begin() + 4 + std::ptrdiff_t(cells_), void_fraction_.begin());
  air_.restore_state(state.subspan(4 + cells_));
}

}  // namespace grainflow
