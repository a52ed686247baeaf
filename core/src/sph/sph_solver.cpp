#include "sph_solver.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace grainflow {

namespace {

constexpr int kMaxHistory = 64;

/// Wall-clock timer that adds to a StageTimes member when it goes out of scope.
class ScopedTimer {
 public:
  explicit ScopedTimer(double& total) : total_(total), start_(omp_get_wtime()) {}
  ~ScopedTimer() { total_ += omp_get_wtime() - start_; }

 private:
  double& total_;
  double start_;
};

FieldSpec spec(std::string name, int components, std::string unit, double initial, std::string description) {
  return FieldSpec{std::move(name), components, std::move(unit), initial, std::move(description)};
}

constexpr std::array<double, 9> kIdentity = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row major

/// The three component columns of a vector field.
std::array<double*, 3> vector_columns(ParticleStore& store, ParticleStore::FieldId field) {
  return {store.component(field, 0), store.component(field, 1), store.component(field, 2)};
}

/// dF/dt = L F, both row major.
std::array<double, 9> deformation_rate_of(const double* L, const double* F) {
  std::array<double, 9> rate{};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      double sum = 0;
      for (int k = 0; k < 3; ++k) sum += L[a * 3 + k] * F[k * 3 + b];
      rate[a * 3 + b] = sum;
    }
  return rate;
}

/// The calling thread's share of the particles 0..n-1 for a pass over their neighbour lists:
/// consecutive particles holding an equal share of the list entries (offsets[n] in all), so
/// that a thread with the dense bed does not wait for one with the dilute stream.
std::pair<std::size_t, std::size_t> thread_block_by_entries(const std::uint32_t* offsets, std::size_t n) {
  const std::size_t threads = std::size_t(omp_get_num_threads()), t = std::size_t(omp_get_thread_num());
  const auto boundary = [&](std::size_t k) {
    const std::uint64_t target = std::uint64_t(offsets[n]) * k / threads;
    return k == threads ? n : std::size_t(std::lower_bound(offsets, offsets + n, target) - offsets);
  };
  return {boundary(t), boundary(t + 1)};
}

/// Particles per block of the sums that must not depend on the number of threads.
constexpr std::size_t kSumBlock = 1024;

/// Particle i's side of the pair force of Eq 17, broadcast over eight pairs or scalar.
template <class T>
struct ForceSide {
  T x, y, z, h, vx, vy, vz, rho, c, s[6];
};

ForceSide<simd::v8d> broadcast_side(const SphSolver::PairPoint& p) {
  ForceSide<simd::v8d> side{simd::broadcast(p.x),  simd::broadcast(p.y),  simd::broadcast(p.z),
                            simd::broadcast(p.h),  simd::broadcast(p.vx), simd::broadcast(p.vy),
                            simd::broadcast(p.vz), simd::broadcast(p.rho), simd::broadcast(p.c), {}};
  for (int c = 0; c < 6; ++c) side.s[c] = simd::broadcast(p.s[c]);
  return side;
}

ForceSide<double> scalar_side(const SphSolver::PairPoint& p) {
  ForceSide<double> side{p.x, p.y, p.z, p.h, p.vx, p.vy, p.vz, p.rho, p.c, {}};
  for (int c = 0; c < 6; ++c) side.s[c] = p.s[c];
  return side;
}

struct PairForceConstants {
  double minus_half_alpha, beta;  ///< of Monaghan's artificial viscosity
};

/// Eq 17's pair term over m0: m0 times it is the acceleration of particle i due to
/// neighbour j, where a holds j's x y z h vx vy vz volume, b its rho c s0..s5 (the two
/// lines of PairPoint), f the kernel gradient factor of the pair, and viscosity_factor what
/// the stabilisation keeps of Monaghan's term (1, or the pair's mean of balsara_switch()).
template <class T>
inline std::array<T, 3> pair_acceleration(const ForceSide<T>& i, const T* a, const T* b, T f, T viscosity_factor,
                                          PairForceConstants constants) {
  const T dx = i.x - a[0], dy = i.y - a[1], dz = i.z - a[2];
  // Monaghan's artificial viscosity between approaching particles (vdotx < 0):
  //   Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij, mu_ij = h_ij vdotx / (r^2 + 0.01 h_ij^2),
  // written with one division.
  const T vdotx = (i.vx - a[4]) * dx + (i.vy - a[5]) * dy + (i.vz - a[6]) * dz;
  const T hij = 0.5 * (i.h + a[3]);
  const T approach = vdotx < 0 ? hij * vdotx : T{};  // h_ij vdotx, or 0
  const T denominator = dx * dx + dy * dy + dz * dz + 0.01 * hij * hij;
  const T viscous = viscosity_factor *
                    (approach * (constants.minus_half_alpha * (i.c + b[1]) * denominator + constants.beta * approach) /
                     (denominator * denominator * 0.5 * (i.rho + b[0])));
  // Eq 17: m0 (sigma_i/rho_i^2 + sigma_j/rho_j^2 - Pi_ij I) . grad_i W_ij, grad_i W_ij = f dx
  // (m0 applied to the sums).
  const T sxx = i.s[0] + b[2] - viscous, syy = i.s[1] + b[3] - viscous, szz = i.s[2] + b[4] - viscous;
  const T sxy = i.s[3] + b[5], syz = i.s[4] + b[6], szx = i.s[5] + b[7];
  return {f * (sxx * dx + sxy * dy + szx * dz), f * (sxy * dx + syy * dy + syz * dz),
          f * (szx * dx + syz * dy + szz * dz)};
}

/// Balsara's switch (J. Comput. Phys. 121, 1995; Monaghan, Rep. Prog. Phys. 68, 2005, Eq 4.7
/// there): f = |div u| / (|div u| + |curl u| + 1e-4 c / h), from the velocity gradient L
/// (row major, L_ab = du_a/dx_b), the wave speed c and the smoothing length h. 1 in pure
/// compression, 0 in pure shear or rotation; 0 where nothing moves and c is 0.
double balsara_switch(const double* L, double c, double h) {
  const double divergence = std::abs(L[0] + L[4] + L[8]);
  const double curl_x = L[7] - L[5], curl_y = L[2] - L[6], curl_z = L[3] - L[1];
  const double curl = std::sqrt(curl_x * curl_x + curl_y * curl_y + curl_z * curl_z);
  const double denominator = divergence + curl + 1e-4 * c / h;
  return denominator > 0 ? divergence / denominator : 0.0;
}

/// Adds a block's boundary report to the step's.
void add_report(const BoundaryStepReport& block, BoundaryStepReport& step) {
  step.reflected += block.reflected;
  step.damped += block.damped;
  auto& loss = step.friction_velocity_loss_m_per_s;
  if (loss.size() < block.friction_velocity_loss_m_per_s.size())
    loss.resize(block.friction_velocity_loss_m_per_s.size(), Eigen::Vector3d::Zero());
  for (std::size_t p = 0; p < block.friction_velocity_loss_m_per_s.size(); ++p)
    loss[p] += block.friction_velocity_loss_m_per_s[p];
}

/// The report of every rank's particles, on every rank (one rank: unchanged).
void sum_report_over_ranks(BoundaryStepReport& report, const Communicator& comm) {
  if (!comm.distributed()) return;
  auto& loss = report.friction_velocity_loss_m_per_s;
  loss.resize(std::size_t(comm.max(double(loss.size()))), Eigen::Vector3d::Zero());
  std::vector<double> values{double(report.reflected), double(report.damped)};
  for (const Eigen::Vector3d& v : loss) values.insert(values.end(), v.data(), v.data() + 3);
  comm.sum(values);
  report.reflected = std::size_t(values[0]);
  report.damped = std::size_t(values[1]);
  for (std::size_t p = 0; p < loss.size(); ++p) loss[p] = Eigen::Map<const Eigen::Vector3d>(&values[2 + 3 * p]);
}

}  // namespace

SphSolver::SphSolver(const SphSettings& settings, const ConstitutiveLaw& law, Boundary& boundary,
                     ParticleStore& store)
    : settings_(settings), law_(law), boundary_(boundary), store_(store), kernel_(settings.dimensions) {
  if (settings_.dimensions != 2 && settings_.dimensions != 3)
    throw std::invalid_argument(fmt::format("the SPH solver works in 2 or 3 dimensions, not {}", settings_.dimensions));
  if (settings_.dimensions == 2 && settings_.deformation_gradient == DeformationGradientMethod::half_sphere)
    throw std::invalid_argument("the half-sphere estimator (Appendix A) is three-dimensional; in 2-D use "
                                "rate_integration");
  if (settings_.dimensions == 2 && !(settings_.slab_depth_m > 0))
    throw std::invalid_argument("2-D needs the depth of the slab its particles stand for");
  fields_.position = store_.add_field(spec("position_m", 3, "m", 0, "particle centre x"));
  fields_.velocity = store_.add_field(spec("velocity_m_per_s", 3, "m/s", 0, "grain velocity u_p"));
  fields_.bulk_density = store_.add_field(spec("bulk_density_kg_per_m3", 1, "kg/m^3", 0, "bulk density rho_b (Eq 16)"));
  fields_.reference_position = store_.add_field(
      spec("reference_position_m", 3, "m", 0, "X, the position in the reference configuration (Eq 11)"));
  fields_.stress = store_.add_field(
      spec("stress_Pa", 6, "Pa", 0, "Cauchy stress tau_ps + tau_pd, tension positive: xx yy zz xy yz zx"));
  fields_.smoothing_length = store_.add_field(
      spec("smoothing_length_m", 1, "m", settings.bed_smoothing_length_m(), "h = eta (m0/rho_b)^(1/d), d = 2 or 3"));
  fields_.wave_speed = store_.add_field(spec("wave_speed_m_per_s", 1, "m/s", 0, "longitudinal wave speed from the law"));
  fields_.air_acceleration = store_.add_interleaved_fields({spec(
      "air_acceleration_m_per_s2", 3, "m/s^2", 0,
      "acceleration the air gives the grain, (S_p - (1 - Phi) grad P) / rho_b of Eq 17; 0 in a vacuum")})[0];
  fields_.neighbour_count =
      store_.add_field(spec("neighbour_count", 1, "1", 0, "particles within 2h (ghosts included); 20-60 in the paper"));
  fields_.reset_inverse = store_.add_field(
      spec("reset_deformation_inverse", 9, "1", 0, "half sphere: F_est^-1 at the last reference reset"));
  fields_.particle_id = store_.add_field(
      spec("particle_id", 1, "1", 0, "the particle's index in the bed's lattice, on any number of ranks"));
  // F and the law's history share one row per particle: the constitutive pass reads them
  // together, as one memory stream (docs/performance.md, "Cost per particle").
  std::vector<FieldSpec> constitutive_state{spec("deformation_gradient", 9, "1", 0, "F = dx/dX, row major (Eq 11)")};
  for (const auto& h : law_.history_fields()) {
    if (store_.find(h.name) || h.name == constitutive_state.front().name)
      throw std::invalid_argument("the constitutive law's history field \"" + h.name +
                                  "\" has the name of a core field; rename it");
    constitutive_state.push_back(h);
    history_size_ += std::size_t(h.components);
  }
  if (history_size_ > kMaxHistory)
    throw std::invalid_argument(fmt::format("the constitutive law asks for {} history values per particle; at most {}",
                                            history_size_, kMaxHistory));
  const auto ids = store_.add_interleaved_fields(constitutive_state);
  fields_.deformation_gradient = ids.front();
  fields_.history.assign(ids.begin() + 1, ids.end());
  skin_m_ = settings_.neighbour_skin_factor * settings_.lattice_spacing_m;
}

void SphSolver::add_particles(const std::vector<Eigen::Vector3d>& positions, double bulk_density_kg_per_m3,
                              std::size_t first_id) {
  const std::size_t first = store_.size();
  store_.resize(first + positions.size());
  const ParticleStore::Column F = store_.rows(fields_.deformation_gradient);
  for (std::size_t k = 0; k < positions.size(); ++k) {
    const std::size_t i = first + k;
    for (int a = 0; a < 3; ++a) {
      store_.component(fields_.position, a)[i] = positions[k][a];
      store_.component(fields_.reference_position, a)[i] = positions[k][a];
      store_.component(fields_.velocity, a)[i] = 0;
    }
    store_.component(fields_.bulk_density, 0)[i] = bulk_density_kg_per_m3;
    store_.component(fields_.particle_id, 0)[i] = double(first_id + k);  // exact below 2^53
    std::copy(kIdentity.begin(), kIdentity.end(), F.row(i));
    for (int c = 0; c < 9; ++c) store_.component(fields_.reset_inverse, c)[i] = kIdentity[c];
  }
  rebuild_needed_ = true;
}

ParticleView SphSolver::particle_view() {
  ParticleView v;
  v.count = store_.size();
  for (int a = 0; a < 3; ++a) {
    v.position_m[a] = store_.component(fields_.position, a);
    v.velocity_m_per_s[a] = store_.component(fields_.velocity, a);
    v.reference_position_m[a] = store_.component(fields_.reference_position, a);
    v.previous_position_m[a] = position_n_[a].size() == v.count ? position_n_[a].data() : v.position_m[a];
  }
  for (int c = 0; c < 6; ++c) v.stress_Pa[c] = store_.component(fields_.stress, c);
  v.smoothing_length_m = store_.component(fields_.smoothing_length, 0);
  v.bulk_density_kg_per_m3 = store_.component(fields_.bulk_density, 0);
  for (int a = 0; a < 3; ++a)
    v.wall_acceleration_m_per_s2[a] = wall_acceleration_[a].size() == v.count ? wall_acceleration_[a].data() : nullptr;
  v.time_step_s = last_dt_;
  return v;
}

void SphSolver::resize_work_arrays() {
  const std::size_t n = store_.size();
  // Only what the integrator and the deformation-gradient method use (memory per particle).
  const bool rk2 = settings_.integrator == Integrator::midpoint_rk2;
  const bool half_sphere = settings_.deformation_gradient == DeformationGradientMethod::half_sphere;
  const std::size_t rk2_n = rk2 ? n : 0, integrated_F_n = rk2 && !half_sphere ? n : 0;
  density_rate_.resize(n);
  acceleration_.resize(3 * n);
  for (auto& w : wall_acceleration_) w.resize(n);
  for (auto& v : position_n_) v.resize(n);
  for (auto& v : velocity_n_) v.resize(rk2_n);
  density_n_.resize(rk2_n);
  velocity_gradient_.resize(9 * n);
  estimated_deformation_gradient_.resize(half_sphere ? 9 * n : 0);
  deformation_rate_.resize(9 * integrated_F_n);
  deformation_gradient_n_.resize(9 * integrated_F_n);
}

void SphSolver::update_smoothing_lengths() {
  const std::size_t n = store_.size();
  const double* rho = store_.component(fields_.bulk_density, 0);
  double* h = store_.component(fields_.smoothing_length, 0);
  const double lo = settings_.smoothing_length_min_factor * settings_.bed_smoothing_length_m();
  const double hi = settings_.smoothing_length_max_factor * settings_.bed_smoothing_length_m();
  const double m0 = settings_.pair_mass(), eta = settings_.smoothing_length_factor;
  const bool plane = settings_.dimensions == 2;  // h = eta (m0/rho_b)^(1/d)
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i)
    h[i] = std::clamp(eta * (plane ? std::sqrt(m0 / rho[i]) : std::cbrt(m0 / rho[i])), lo, hi);
}

bool SphSolver::neighbour_lists_valid() const {
  const std::size_t n = store_.size();
  if (rebuild_needed_ || position_at_build_[0].size() != n) return !comm_.any(true);
  double max_move2 = 0, max_growth = 0;
  const double* x[3] = {store_.component(fields_.position, 0), store_.component(fields_.position, 1),
                        store_.component(fields_.position, 2)};
  const double* h = store_.component(fields_.smoothing_length, 0);
#pragma omp parallel for schedule(static) reduction(max : max_move2, max_growth)
  for (std::size_t i = 0; i < n; ++i) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double d = x[a][i] - position_at_build_[a][i];
      d2 += d * d;
    }
    max_move2 = std::max(max_move2, d2);
    max_growth = std::max(max_growth, h[i] - smoothing_length_at_build_[i]);
  }
  // A pair left out at the build was at least h_i + h_j + skin apart; it cannot have come
  // within h_i + h_j while the particles moved less than this and h grew less than this.
  return !comm_.any(!(2.0 * std::sqrt(max_move2) + 2.0 * max_growth < skin_m_));
}

void SphSolver::rebuild() {
  ScopedTimer timer(times_.neighbour_search);
  {
    ParticleView view = particle_view();
    boundary_.wrap_periodic(view);
  }
  if (decomposition_) decomposition_->migrate(store_, fields_.position);
  const std::size_t n = store_.size();
  double h_max = 0;
  {
    const double* h = store_.component(fields_.smoothing_length, 0);
    for (std::size_t i = 0; i < n; ++i) h_max = std::max(h_max, h[i]);
  }
  const double range = 2.0 * comm_.max(h_max) + skin_m_;
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(range);
  grid_ = CellGrid(settings_.domain_min_m - margin, settings_.domain_max_m + margin, range);

  const auto real = [&](ParticleStore::FieldId f, int c) { return std::span<const double>(store_.component(f, c), n); };
  const auto order =
      cell_sort_order(grid_, real(fields_.position, 0), real(fields_.position, 1), real(fields_.position, 2));
  store_.permute(order);

  make_halo_and_ghosts(range);
  classify_images();
  const std::size_t all = first_ghost_ + ghosts_.size();
  // One more record after the ghosts: a sentinel far away, with no volume, which pads the
  // neighbour lists to whole groups of eight for the vectorised pair loops.
  points_.resize(all + 1);
  points_[all] = PairPoint{1e30, 1e30, 1e30, settings_.bed_smoothing_length_m(), 0, 0, 0, 0, 1, 0, {0, 0, 0, 0, 0, 0}};
  reference_points_.assign(settings_.deformation_gradient == DeformationGradientMethod::half_sphere ? all + 1 : 0,
                           ReferencePoint{});
  wall_weight_.assign(all + 1, 0.0);
  for (std::size_t g = 0; g < ghosts_.size(); ++g)
    wall_weight_[first_ghost_ + g] = images_[ghosts_[g].image].exerts_wall_force ? 1.0 : 0.0;
  // Balsara's switch per record, the sentinel's 0 (its pairs have no kernel gradient).
  viscosity_switch_.assign(settings_.stabilisation == Stabilisation::balsara ? all + 1 : 0, 0.0);
  resize_work_arrays();
  pack_kinematics();

  std::array<std::vector<double>, 3> coordinates;
  std::vector<double> radius(all);
  for (auto& c : coordinates) c.resize(all);
  for (std::size_t k = 0; k < all; ++k) {
    coordinates[0][k] = points_[k].x;
    coordinates[1][k] = points_[k].y;
    coordinates[2][k] = points_[k].z;
    radius[k] = points_[k].h;
  }
  PairFilter filter;
  std::vector<std::uint8_t> near_wall;
  if (boundary_.filters_pairs()) {
    // A pair can only be hidden by an interior wall if one of its points lies within the
    // interaction range of that wall; the boundary is asked only about those pairs.
    near_wall.resize(all);
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < all; ++k)
      near_wall[k] = boundary_.near_interior_wall({coordinates[0][k], coordinates[1][k], coordinates[2][k]}, range);
    filter.concerned = near_wall;
    filter.accepts = [this, &coordinates](std::uint32_t i, std::uint32_t j) {
      const auto at = [&](std::size_t k) {
        return Eigen::Vector3d(coordinates[0][k], coordinates[1][k], coordinates[2][k]);
      };
      if (j < first_ghost_) return boundary_.pair_visible(at(i), at(j));
      const Ghost& g = ghosts_[j - first_ghost_];
      return boundary_.ghost_visible(images_[g.image], at(g.source), at(i));
    };
  }
  build_neighbour_list(grid_, coordinates[0], coordinates[1], coordinates[2], radius, n, skin_m_, filter,
                       PairListKind::full, neighbours_);
  pad_neighbour_lists(std::uint32_t(all));
  for (int a = 0; a < 3; ++a) {
    const double* x = store_.component(fields_.position, a);
    position_at_build_[a].assign(x, x + n);
  }
  const double* h = store_.component(fields_.smoothing_length, 0);  // after the halo's visit to the store
  smoothing_length_at_build_.assign(h, h + n);
  rebuild_needed_ = false;
  ++rebuilds_;
}

void SphSolver::make_halo_and_ghosts(double range_m) {
  const std::size_t n = store_.size();
  images_.clear();
  ghosts_.clear();
  boundary_.make_ghosts(particle_view(), range_m, images_, ghosts_);
  first_ghost_ = n;
  if (!decomposition_) return;
  // The other ranks need this rank's particles near their boxes, and those whose images
  // (a periodic copy across the domain, a mirror) are: the boundary's ghosts of this rank's
  // particles say where the images lie.
  const double* x[3] = {store_.component(fields_.position, 0), store_.component(fields_.position, 1),
                        store_.component(fields_.position, 2)};
  std::vector<std::pair<std::uint32_t, Eigen::Vector3d>> image_points;
  image_points.reserve(ghosts_.size());
  for (const Ghost& g : ghosts_) {
    const GhostImage& im = images_[g.image];
    image_points.emplace_back(g.source,
                              im.position_map * Eigen::Vector3d(x[0][g.source], x[1][g.source], x[2][g.source]) +
                                  im.position_offset_m);
  }
  decomposition_->plan_halo({x[0], x[1], x[2]}, n, image_points, range_m);
  // The halo joins the store while the boundary makes the ghosts of both (its particles'
  // images that this rank's particles see), and leaves it again: the store holds this
  // rank's particles only.
  store_.append_rows(decomposition_->halo_rows(store_));
  images_.clear();
  ghosts_.clear();
  boundary_.make_ghosts(particle_view(), range_m, images_, ghosts_);
  store_.resize(n);
  first_ghost_ = n + decomposition_->halo_size();
}

void SphSolver::refresh_halo_records(bool stress_stage) {
  if (!decomposition_) return;
  static_assert(sizeof(PairPoint) == 16 * sizeof(double) && sizeof(ReferencePoint) == 6 * sizeof(double));
  const std::size_t n = store_.size();
  // A pair record's part that the stage changed: the kinematics' x y z h u volume rho, or
  // the stress stage's volume rho c sigma (leapfrog advances the density between them).
  constexpr std::size_t kinematics_first = 0, kinematics_count = offsetof(PairPoint, c) / sizeof(double);
  constexpr std::size_t stress_first = offsetof(PairPoint, volume) / sizeof(double),
                        stress_count = sizeof(PairPoint) / sizeof(double) - stress_first;
  decomposition_->refresh(reinterpret_cast<double*>(points_.data()), 16, n,
                          stress_stage ? stress_first : kinematics_first,
                          stress_stage ? stress_count : kinematics_count);
  if (!stress_stage && !reference_points_.empty())
    decomposition_->refresh(reinterpret_cast<double*>(reference_points_.data()), 6, n);
  if (stress_stage && !viscosity_switch_.empty()) decomposition_->refresh(viscosity_switch_.data(), 1, n);
}

void SphSolver::distribute(const Communicator& comm, Holding holding) {
  comm_ = comm;
  if (!comm.distributed()) return;
  decomposition_ = std::make_unique<GrainDecomposition>(comm, settings_.domain_min_m, settings_.domain_max_m);
  if (holding == Holding::every_particle) decomposition_->keep_own_block(store_);
  rebuild_needed_ = true;
}

std::size_t SphSolver::halo_size() const { return decomposition_ ? decomposition_->halo_size() : 0; }

const ParticleStore& SphSolver::particles_of_all_ranks(ParticleStore& scratch) const {
  if (!decomposition_) return store_;
  scratch = store_.same_fields();
  decomposition_->gather(store_, scratch);
  return scratch;
}

void SphSolver::pad_neighbour_lists(std::uint32_t sentinel) {
  const std::size_t n = store_.size();
  std::vector<std::uint32_t> offsets(n + 1, 0), indices;
  for (std::size_t i = 0; i < n; ++i) offsets[i + 1] = offsets[i] + (std::uint32_t(neighbours_.size(i)) + 7u) / 8u * 8u;
  indices.assign(offsets[n], sentinel);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i)
    std::copy(neighbours_.indices.begin() + neighbours_.offsets[i], neighbours_.indices.begin() + neighbours_.offsets[i + 1],
              indices.begin() + offsets[i]);
  neighbours_.offsets = std::move(offsets);
  neighbours_.indices = std::move(indices);
}

void SphSolver::pack_kinematics() {
  ScopedTimer timer(times_.ghosts);
  const std::size_t n = store_.size();
  const double* x[3];
  const double* v[3];
  const double* X[3];
  for (int a = 0; a < 3; ++a) {
    x[a] = store_.component(fields_.position, a);
    v[a] = store_.component(fields_.velocity, a);
    X[a] = store_.component(fields_.reference_position, a);
  }
  const double* rho = store_.component(fields_.bulk_density, 0);
  const double* h = store_.component(fields_.smoothing_length, 0);
  const double m0 = settings_.pair_mass();
  const bool half_sphere = !reference_points_.empty();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    PairPoint& p = points_[i];
    p.x = x[0][i];
    p.y = x[1][i];
    p.z = x[2][i];
    p.h = h[i];
    p.vx = v[0][i];
    p.vy = v[1][i];
    p.vz = v[2][i];
    p.rho = rho[i];
    p.volume = m0 / rho[i];
    if (half_sphere)
      for (int a = 0; a < 3; ++a) {
        reference_points_[i].u[a] = x[a][i] - X[a][i];
        reference_points_[i].X[a] = X[a][i];
      }
  }
  refresh_halo_records(false);
  pack_ghost_kinematics();
}

void SphSolver::classify_images() {
  image_axis_aligned_.resize(images_.size());
  for (std::size_t k = 0; k < images_.size(); ++k) image_axis_aligned_[k] = images_[k].axis_aligned();
  traction_normal_.assign(images_.size(), Eigen::Vector3d::Zero());
  for (std::size_t k = 0; k < images_.size(); ++k) {
    const GhostImage& im = images_[k];
    if (!im.extrapolate_traction || im.mirror_stress) continue;
    // A single mirror's map is I - 2 n n^T (a translation along the mirror's plane, as a
    // periodic face adds, leaves it so): (I - P) / 2 = n n^T, of trace 1.
    const Eigen::Matrix3d normal_projector = 0.5 * (Eigen::Matrix3d::Identity() - im.position_map);
    if (std::abs(normal_projector.trace() - 1.0) > 1e-12) continue;  // two or three mirrors: copied
    Eigen::Index column = 0;
    normal_projector.diagonal().maxCoeff(&column);
    traction_normal_[k] = normal_projector.col(column).normalized();
  }
  continuity_velocity_offset_.clear();
  for (const GhostImage& im : images_) continuity_velocity_offset_.push_back(im.velocity_map - im.position_map);
  any_continuity_offset_ = std::any_of(continuity_velocity_offset_.begin(), continuity_velocity_offset_.end(),
                                       [](const Eigen::Matrix3d& d) { return !d.isZero(0.0); });
}

void SphSolver::pack_ghost_kinematics() {
  // Ghosts: the image map applied to their source (positions and labels mirrored or
  // translated, velocities with the normal component reversed at walls). An axis-aligned
  // map is a sign per axis; an inclined mirror, a full matrix.
  const std::size_t ghost_count = ghosts_.size();
  const bool half_sphere = !reference_points_.empty();
#pragma omp parallel for schedule(static)
  for (std::size_t g = 0; g < ghost_count; ++g) {
    const std::size_t s = ghosts_[g].source, k = first_ghost_ + g;
    const GhostImage& im = images_[ghosts_[g].image];
    const PairPoint& src = points_[s];
    PairPoint& p = points_[k];
    const Eigen::Matrix3d& P = im.position_map;
    const Eigen::Matrix3d& V = im.velocity_map;
    const Eigen::Vector3d& o = im.position_offset_m;
    if (image_axis_aligned_[ghosts_[g].image]) {
      p.x = P(0, 0) * src.x + o[0];
      p.y = P(1, 1) * src.y + o[1];
      p.z = P(2, 2) * src.z + o[2];
      p.vx = V(0, 0) * src.vx;
      p.vy = V(1, 1) * src.vy;
      p.vz = V(2, 2) * src.vz;
    } else {
      const Eigen::Vector3d x = P * Eigen::Vector3d(src.x, src.y, src.z) + o;
      const Eigen::Vector3d v = V * Eigen::Vector3d(src.vx, src.vy, src.vz);
      p.x = x[0], p.y = x[1], p.z = x[2];
      p.vx = v[0], p.vy = v[1], p.vz = v[2];
    }
    p.h = src.h;
    p.rho = src.rho;
    p.volume = src.volume;
    if (half_sphere) {
      // x - X of an image is the image map's linear part applied to the source's.
      const ReferencePoint& from = reference_points_[s];
      ReferencePoint& to = reference_points_[k];
      if (image_axis_aligned_[ghosts_[g].image]) {
        for (int a = 0; a < 3; ++a) {
          to.u[a] = P(a, a) * from.u[a];
          to.X[a] = P(a, a) * from.X[a] + o[a];
        }
      } else {
        const Eigen::Vector3d u = P * Eigen::Vector3d(from.u[0], from.u[1], from.u[2]);
        const Eigen::Vector3d X = P * Eigen::Vector3d(from.X[0], from.X[1], from.X[2]) + o;
        for (int a = 0; a < 3; ++a) {
          to.u[a] = u[a];
          to.X[a] = X[a];
        }
      }
    }
  }
}

void SphSolver::add_weight_across_wall(const Eigen::Vector3d& n, const PairPoint& source, PairPoint& ghost) const {
  // GhostImage::extrapolate_traction: sigma_ghost = sigma_source - s rho_b (g n^T + n g^T -
  // (g . n) n n^T) with s = n . (x_ghost - x_source); the records hold sigma / rho_b^2.
  const Eigen::Vector3d& g = settings_.gravity_m_per_s2;
  const double s = n.dot(Eigen::Vector3d(ghost.x - source.x, ghost.y - source.y, ghost.z - source.z));
  const Eigen::Matrix3d change =
      (-s / source.rho) * (g * n.transpose() + n * g.transpose() - g.dot(n) * n * n.transpose());
  ghost.s[0] += change(0, 0);
  ghost.s[1] += change(1, 1);
  ghost.s[2] += change(2, 2);
  ghost.s[3] += change(0, 1);
  ghost.s[4] += change(1, 2);
  ghost.s[5] += change(2, 0);
}

void SphSolver::pack_ghost_stress() {
  ScopedTimer timer(times_.ghosts);
  refresh_halo_records(true);
  // The real particles' records were written by the constitutive pass; ghosts copy their
  // source's, or carry its mirror image R s R^T (for an axis-aligned mirror, s_ab times the
  // signs of axes a and b).
  // Component c of the symmetric tensor pairs axes (a, b): xx yy zz xy yz zx.
  static constexpr int first_axis[6] = {0, 1, 2, 0, 1, 2};
  static constexpr int second_axis[6] = {0, 1, 2, 1, 2, 0};
  const std::size_t ghost_count = ghosts_.size();
#pragma omp parallel for schedule(static)
  for (std::size_t g = 0; g < ghost_count; ++g) {
    const GhostImage& im = images_[ghosts_[g].image];
    const PairPoint& src = points_[ghosts_[g].source];
    PairPoint& p = points_[first_ghost_ + g];
    if (!im.mirror_stress || image_axis_aligned_[ghosts_[g].image]) {
      for (int c = 0; c < 6; ++c) {
        const double sign =
            im.mirror_stress ? im.position_map(first_axis[c], first_axis[c]) * im.position_map(second_axis[c], second_axis[c])
                             : 1.0;
        p.s[c] = sign * src.s[c];
      }
    } else {
      Eigen::Matrix3d s;
      s << src.s[0], src.s[3], src.s[5], src.s[3], src.s[1], src.s[4], src.s[5], src.s[4], src.s[2];
      const Eigen::Matrix3d& R = im.position_map;
      const Eigen::Matrix3d mirrored = R * s * R.transpose();
      for (int c = 0; c < 6; ++c) p.s[c] = mirrored(first_axis[c], second_axis[c]);
    }
    const Eigen::Vector3d& n = traction_normal_[ghosts_[g].image];
    if (n[0] != 0 || n[1] != 0 || n[2] != 0) add_weight_across_wall(n, src, p);
    p.c = src.c;
    // |div u| and |curl u| are the same in a mirror image.
    if (!viscosity_switch_.empty()) viscosity_switch_[first_ghost_ + g] = viscosity_switch_[ghosts_[g].source];
    p.rho = src.rho;  // as packed with the kinematics, or advanced since (leapfrog)
    p.volume = src.volume;
  }
}

namespace {

/// How many particles ahead the pair loops ask for their neighbours' records. The records
/// of a particle's neighbours lie in three layers of cells, far apart in memory once the
/// particles no longer fit in the caches, and the hardware does not see those loads
/// coming: at 1,008,000 particles this takes a third to a half off the pair passes
/// (docs/performance.md, "Cost per particle").
constexpr std::size_t kPrefetchDistance = 3;
/// Whether the pair loops prefetch: only once the records (ghosts included) outgrow the
/// caches. Below that the caches hold them and asking costs more than it brings (column, 1
/// thread: 2-4 % slower with 9000 and 18,000 particles, 2.8 and 5.5 MB of records; 5-20 %
/// faster with 36,000, 10.8 MB; the flowing 9000-particle hopper has 3.9 MB).
bool prefetch_pays(std::size_t records) { return records * sizeof(SphSolver::PairPoint) > (std::size_t(8) << 20); }

/// Asks for the cache line `byte_offset` bytes into every neighbour record of particle i.
template <class Point>
void prefetch_neighbours(const Point* pts, const std::uint32_t* offsets, const std::uint32_t* index, std::size_t i,
                         std::size_t byte_offset) {
  for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k)
    __builtin_prefetch(reinterpret_cast<const char*>(&pts[index[k]]) + byte_offset);
}

/// Sums of one particle's kinematics over its neighbours (see kinematics_pass()).
struct KinematicSums {
  double drho, L[9], M[6], neighbours;
};

/// The vectorised neighbour loop of the kinematics pass for particle i, eight neighbours at a
/// time (the list is padded to groups of eight); also stores each pair's kernel-gradient
/// factor f in pair_f for the force pass.
template <class Point>
KinematicSums kinematic_sums(const Point& pi, const Point* pts, const std::uint32_t* index, std::uint32_t begin,
                             std::uint32_t end, double m0, const CubicSplineKernel kernel, simd::v8d* pair_f) {
  using simd::v8d;
  const v8d xi = simd::broadcast(pi.x), yi = simd::broadcast(pi.y), zi = simd::broadcast(pi.z),
            hi = simd::broadcast(pi.h), vxi = simd::broadcast(pi.vx), vyi = simd::broadcast(pi.vy),
            vzi = simd::broadcast(pi.vz);
  v8d drho{}, L[9]{}, M[6]{}, neighbours{};
  for (std::uint32_t k = begin; k < end; k += 8) {
    v8d rows[8], c[8];  // c: x y z h vx vy vz volume of eight neighbours
    for (int l = 0; l < 8; ++l) rows[l] = *reinterpret_cast<const v8d*>(&pts[index[k + l]]);
    simd::transpose8(rows, c);
    const v8d dx = xi - c[0], dy = yi - c[1], dz = zi - c[2];
    const v8d r2 = dx * dx + dy * dy + dz * dz;
    const v8d hij = 0.5 * (hi + c[3]);
    const v8d f = kernel.gradient_factor(simd::sqrt(r2), hij);
    neighbours += r2 < 4.0 * hij * hij ? simd::broadcast(1.0) : v8d{};
    pair_f[k / 8] = f;
    const v8d dvx = vxi - c[4], dvy = vyi - c[5], dvz = vzi - c[6];
    drho += f * (dvx * dx + dvy * dy + dvz * dz);
    const v8d w = -c[7] * f;
    L[0] += w * dvx * dx;
    L[1] += w * dvx * dy;
    L[2] += w * dvx * dz;
    L[3] += w * dvy * dx;
    L[4] += w * dvy * dy;
    L[5] += w * dvy * dz;
    L[6] += w * dvz * dx;
    L[7] += w * dvz * dy;
    L[8] += w * dvz * dz;
    M[0] += w * dx * dx;
    M[1] += w * dy * dy;
    M[2] += w * dz * dz;
    M[3] += w * dx * dy;
    M[4] += w * dy * dz;
    M[5] += w * dz * dx;
  }
  // The seventeen sums across lanes, eight at a time (simd::sum8: the same bits as one by one).
  KinematicSums sums{};
  simd::sum8(L, sums.L);
  const v8d rest[8] = {L[8], M[0], M[1], M[2], M[3], M[4], M[5], drho};
  double rest_sums[8];
  simd::sum8(rest, rest_sums);
  sums.L[8] = rest_sums[0];
  std::copy_n(rest_sums + 1, 6, sums.M);
  sums.drho = m0 * rest_sums[7];
  sums.neighbours = simd::sum(neighbours);
  return sums;
}

}  // namespace

void SphSolver::kinematics_pass() {
  ScopedTimer timer(times_.kinematics);
  const std::size_t n = store_.size();
  const double m0 = settings_.pair_mass();
  const PairPoint* pts = points_.data();
  const std::uint32_t* offsets = neighbours_.offsets.data();
  const std::uint32_t* index = neighbours_.indices.data();
  const CubicSplineKernel kernel = kernel_;
  const bool correct = settings_.velocity_gradient_correction;
  const bool plane = settings_.dimensions == 2;
  pair_gradient_factor_.resize(neighbours_.indices.size() / 8);
  simd::v8d* pair_f = pair_gradient_factor_.data();
  const bool prefetch = prefetch_pays(points_.size());
  double* neighbour_count = store_.component(fields_.neighbour_count, 0);

  // With g = grad_i W_ij = f dx (f kept for the force pass of this stage):
  //   Eq 16: d rho_i/dt = sum_j m0 (u_i - u_j) . g
  //   L_i = sum_j V_j (u_j - u_i) (x) g = -sum_j V_j f du (x) dx
  //   M_i = -sum_j V_j f dx (x) dx, the kernel-gradient correction (symmetric).
#pragma omp parallel
  {
    const auto [first, last] = thread_block_by_entries(offsets, n);
    for (std::size_t i = first; i < last; ++i) {
      if (prefetch && i + kPrefetchDistance < last) prefetch_neighbours(pts, offsets, index, i + kPrefetchDistance, 0);
      const KinematicSums sums = kinematic_sums(pts[i], pts, index, offsets[i], offsets[i + 1], m0, kernel, pair_f);
      density_rate_[i] = sums.drho;
      neighbour_count[i] = sums.neighbours;
      Eigen::Matrix3d L;
      L << sums.L[0], sums.L[1], sums.L[2], sums.L[3], sums.L[4], sums.L[5], sums.L[6], sums.L[7], sums.L[8];
      if (correct) {
        const double* m = sums.M;
        Eigen::Matrix3d M;
        M << m[0], m[3], m[5], m[3], m[1], m[4], m[5], m[4], m[2];
        // Exact for linear velocity fields. A particle on a flat free surface has det M of
        // about 1/8; below 0.1 (edges, corners, the dilute stream) the neighbourhood is too
        // sparse for the inverse not to amplify noise, and L stays uncorrected.
        // In 2-D nothing varies along y and M_yy is 0: the identity stands in for it.
        if (plane) M(1, 1) = 1;
        if (M.determinant() > 0.1) L = (L * M.inverse()).eval();
      }
      for (int c = 0; c < 9; ++c) velocity_gradient_[9 * i + c] = L(c / 3, c % 3);
    }
  }
  if (any_continuity_offset_) correct_continuity_at_images();
}

void SphSolver::correct_continuity_at_images() {
  // Eq 16 sees a ghost moving with the image of its source's velocity, P u_s (P the position
  // map's linear part: the normal component reversed across a mirror, all of it copied by a
  // translation), whatever velocity the boundary gives it for the stress (velocity_map V):
  // a no-slip wall's -u_s makes the velocity jump by twice the slip across the wall, and
  // that jump's tangential derivative, in a disordered row, fed Eq 16 a divergence that is
  // not there (the incline's floor particles diluted to negative densities within 3 s).
  // Only pairs with an image whose V differs from P change: d rho_i += m0 f ((V - P) u_s) . dx.
  const std::size_t n = store_.size(), g0 = first_ghost_, ghost_count = ghosts_.size();
  const double m0 = settings_.pair_mass();
  const PairPoint* pts = points_.data();
  const std::uint32_t* offsets = neighbours_.offsets.data();
  const std::uint32_t* index = neighbours_.indices.data();
  const simd::v8d* pair_f = pair_gradient_factor_.data();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    double correction = 0;
    for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k) {
      const std::size_t j = index[k];
      if (j < g0 || j >= g0 + ghost_count) continue;  // a real neighbour or the padding
      const Eigen::Matrix3d& offset = continuity_velocity_offset_[ghosts_[j - g0].image];
      if (offset.isZero(0.0)) continue;
      const PairPoint& source = pts[ghosts_[j - g0].source];
      const Eigen::Vector3d du = offset * Eigen::Vector3d(source.vx, source.vy, source.vz);
      const Eigen::Vector3d dx(pts[i].x - pts[j].x, pts[i].y - pts[j].y, pts[i].z - pts[j].z);
      correction += pair_f[k / 8][k % 8] * du.dot(dx);
    }
    density_rate_[i] += m0 * correction;
  }
}

void SphSolver::half_sphere_pass() {
  ScopedTimer timer(times_.kinematics);
  const std::size_t n = store_.size();
  const PairPoint* pts = points_.data();
  const ReferencePoint* refs = reference_points_.data();
  const std::uint32_t* offsets = neighbours_.offsets.data();
  const std::uint32_t* index = neighbours_.indices.data();
  const double factor2 = settings_.half_sphere_radius_factor * settings_.half_sphere_radius_factor;

  // Appendix A: in the sphere of radius 1.2 h around particle i, split in two halves A
  // (x_j,a > x_i,a) and B (x_j,a < x_i,a) for each axis a, average (x - X) and X_a.
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const PairPoint& pi = pts[i];
    double count[3][2] = {{0}}, u_sum[3][2][3] = {{{0}}}, X_sum[3][2] = {{0}};
    for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k) {
      const std::uint32_t j = index[k];
      const double dx[3] = {pts[j].x - pi.x, pts[j].y - pi.y, pts[j].z - pi.z};
      if (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2] >= factor2 * pi.h * pi.h) continue;
      for (int a = 0; a < 3; ++a) {
        if (dx[a] == 0) continue;  // on the dividing plane: in neither half
        const int half = dx[a] > 0 ? 0 : 1;
        count[a][half] += 1;
        for (int b = 0; b < 3; ++b) u_sum[a][half][b] += refs[j].u[b];
        X_sum[a][half] += refs[j].X[a];
      }
    }
    const ReferencePoint& ri = refs[i];
    // dF_ba = delta_ba + [<x-X>_A - <x-X>_B]_b / [<X_a>_A - <X_a>_B]. An empty half is
    // replaced by the particle itself (one-sided difference); with both empty, or a
    // degenerate spread of X (under a tenth of h), the column keeps the identity.
    for (int a = 0; a < 3; ++a) {
      double column[3] = {0, 0, 0};
      column[a] = 1.0;
      if (count[a][0] > 0 || count[a][1] > 0) {
        double X_mean[2], u_mean[2][3];
        for (int half = 0; half < 2; ++half) {
          const double c = count[a][half];
          X_mean[half] = c > 0 ? X_sum[a][half] / c : ri.X[a];
          for (int b = 0; b < 3; ++b) u_mean[half][b] = c > 0 ? u_sum[a][half][b] / c : ri.u[b];
        }
        const double spread = X_mean[0] - X_mean[1];
        if (std::abs(spread) > 0.1 * pi.h)
          for (int b = 0; b < 3; ++b) column[b] += (u_mean[0][b] - u_mean[1][b]) / spread;
      }
      for (int b = 0; b < 3; ++b) estimated_deformation_gradient_[9 * i + b * 3 + a] = column[b];
    }
  }
}

void SphSolver::constitutive_pass(bool commit) {
  ScopedTimer timer(times_.constitutive);
  const std::size_t n = store_.size();
  const bool half_sphere = settings_.deformation_gradient == DeformationGradientMethod::half_sphere;
  const Eigen::Vector3d main_direction = settings_.gravity_m_per_s2.norm() > 0
                                             ? Eigen::Vector3d(settings_.gravity_m_per_s2.normalized())
                                             : Eigen::Vector3d(0, 0, -1);
  // A particle's row: the stored deformation gradient F (row major), then the history
  // fields, one after the other in the law's order (registered so in the constructor).
  const ParticleStore::Column state = store_.rows(fields_.deformation_gradient);
  const std::size_t history_at =
      fields_.history.empty()
          ? 0
          : store_.field(fields_.history.front()).offset - store_.field(fields_.deformation_gradient).offset;
  double* Gc[9];  // half sphere: inverse of the estimate at the last reference reset
  for (int c = 0; c < 9; ++c) Gc[c] = store_.component(fields_.reset_inverse, c);
  double* stress[6];
  for (int c = 0; c < 6; ++c) stress[c] = store_.component(fields_.stress, c);
  double* wave = store_.component(fields_.wave_speed, 0);
  const double* rho = store_.component(fields_.bulk_density, 0);
  const std::size_t hs = history_size_;
  const bool switched = settings_.stabilisation == Stabilisation::balsara;

  // Each particle's result does not depend on which thread made it.
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    double* const F = state.row(i);
    double* const history = F + history_at;
    MaterialPoint point;
    Eigen::Matrix3d estimated;  // half sphere: F relative to the lattice labels X
    for (int c = 0; c < 9; ++c) {
      point.velocity_gradient_per_s(c / 3, c % 3) = velocity_gradient_[9 * i + c];
      if (half_sphere) estimated(c / 3, c % 3) = estimated_deformation_gradient_[9 * i + c];
    }
    if (half_sphere) {
      // F relative to the particle's own reference: F_est F_est(at the last reset)^-1.
      Eigen::Matrix3d reset_inverse;
      for (int c = 0; c < 9; ++c) reset_inverse(c / 3, c % 3) = Gc[c][i];
      point.deformation_gradient = estimated * reset_inverse;
      for (int c = 0; c < 9; ++c) F[c] = point.deformation_gradient(c / 3, c % 3);
    } else {
      for (int c = 0; c < 9; ++c) point.deformation_gradient(c / 3, c % 3) = F[c];
    }
    point.bulk_density_kg_per_m3 = rho[i];
    point.main_direction = main_direction;
    double next[kMaxHistory];
    MaterialResponse response;
    law_.evaluate(point, std::span<const double>(history, hs), std::span<double>(next, hs), response);
    const Eigen::Matrix3d& s = response.stress_Pa;
    stress[0][i] = s(0, 0);
    stress[1][i] = s(1, 1);
    stress[2][i] = s(2, 2);
    stress[3][i] = 0.5 * (s(0, 1) + s(1, 0));
    stress[4][i] = 0.5 * (s(1, 2) + s(2, 1));
    stress[5][i] = 0.5 * (s(2, 0) + s(0, 2));
    wave[i] = response.wave_speed_m_per_s;
    PairPoint& packed = points_[i];  // what the force pass reads
    const double inv_rho2 = 1.0 / (rho[i] * rho[i]);
    for (int c = 0; c < 6; ++c) packed.s[c] = stress[c][i] * inv_rho2;
    packed.c = wave[i];
    if (switched) viscosity_switch_[i] = balsara_switch(&velocity_gradient_[9 * i], wave[i], packed.h);
    if (commit) {
      std::copy_n(next, hs, history);
      if (response.reset_reference) reset_reference(i, estimated, F);
    }
    if (!deformation_rate_.empty()) {  // the midpoint rule's dF/dt (the leapfrog's is in its update)
      const std::array<double, 9> rate = deformation_rate_of(&velocity_gradient_[9 * i], F);
      std::copy(rate.begin(), rate.end(), deformation_rate_.begin() + 9 * i);
    }
  }
}

void SphSolver::reset_reference(std::size_t i, const Eigen::Matrix3d& estimated, double* F) {
  // The current configuration becomes the particle's reference. With the half-sphere
  // estimator the lattice labels X stay (moving X_i would jolt the neighbours' estimates,
  // see docs/model.md) and the particle remembers F_est^-1 instead.
  if (settings_.deformation_gradient == DeformationGradientMethod::half_sphere) {
    const bool invertible = std::abs(estimated.determinant()) > 1e-6;
    const Eigen::Matrix3d inverse = invertible ? Eigen::Matrix3d(estimated.inverse()) : Eigen::Matrix3d::Identity();
    for (int c = 0; c < 9; ++c) store_.component(fields_.reset_inverse, c)[i] = inverse(c / 3, c % 3);
  } else {
    for (int a = 0; a < 3; ++a)
      store_.component(fields_.reference_position, a)[i] = store_.component(fields_.position, a)[i];
    std::copy(kIdentity.begin(), kIdentity.end(), F);
  }
}

void SphSolver::force_pass() {
  ScopedTimer timer(times_.forces);
  acceleration_pass();
  sum_wall_force();
  if (attribute_wall_forces_) attribute_wall_forces_to_images();
}

void SphSolver::acceleration_pass() {
  const std::size_t n = store_.size();
  const double m0 = settings_.pair_mass();
  const PairForceConstants constants{-0.5 * settings_.artificial_viscosity_alpha, settings_.artificial_viscosity_beta};
  const bool plane = settings_.dimensions == 2;
  const Eigen::Vector3d gravity = settings_.gravity_m_per_s2;
  const PairPoint* pts = points_.data();
  const double* wall = wall_weight_.data();
  const double* viscosity_switch = viscosity_switch_.empty() ? nullptr : viscosity_switch_.data();
  const std::uint32_t* offsets = neighbours_.offsets.data();
  const std::uint32_t* index = neighbours_.indices.data();
  const simd::v8d* pair_f = pair_gradient_factor_.data();  // from this stage's kinematics pass
  const ParticleStore::Column air = store_.rows(fields_.air_acceleration);
  const bool prefetch = prefetch_pays(points_.size());

#pragma omp parallel
  {
    const auto [first, last] = thread_block_by_entries(offsets, n);
    for (std::size_t i = first; i < last; ++i) {
      if (prefetch && i + kPrefetchDistance < last) {  // both lines, one sweep each (faster than one sweep for both)
        prefetch_neighbours(pts, offsets, index, i + kPrefetchDistance, 0);
        prefetch_neighbours(pts, offsets, index, i + kPrefetchDistance, offsetof(PairPoint, rho));
      }
      using simd::v8d;
      const ForceSide<v8d> pi = broadcast_side(pts[i]);
      v8d axv{}, ayv{}, azv{}, wxv{}, wyv{}, wzv{};
      for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; k += 8) {
        v8d rows[8], a[8], b[8];  // a: x y z h vx vy vz volume; b: rho c s0..s5 of eight neighbours
        for (int l = 0; l < 8; ++l) rows[l] = *reinterpret_cast<const v8d*>(&pts[index[k + l]]);
        simd::transpose8(rows, a);
        for (int l = 0; l < 8; ++l) rows[l] = *reinterpret_cast<const v8d*>(&pts[index[k + l]].rho);
        simd::transpose8(rows, b);
        v8d w, viscosity_factor = simd::broadcast(1.0);
        for (int l = 0; l < 8; ++l) w[l] = wall[index[k + l]];
        if (viscosity_switch)
          for (int l = 0; l < 8; ++l) viscosity_factor[l] = 0.5 * (viscosity_switch[i] + viscosity_switch[index[k + l]]);
        const std::array<v8d, 3> f = pair_acceleration(pi, a, b, pair_f[k / 8], viscosity_factor, constants);
        axv += f[0];
        ayv += f[1];
        azv += f[2];
        wxv += w * f[0];
        wyv += w * f[1];
        wzv += w * f[2];
      }
      const v8d sums_of[8] = {axv, ayv, azv, wxv, wyv, wzv, v8d{}, v8d{}};
      double sums[8];
      simd::sum8(sums_of, sums);
      const double ax = sums[0], ay = sums[1], az = sums[2], wx = sums[3], wy = sums[4], wz = sums[5];
      double* const a = &acceleration_[3 * i];
      a[0] = m0 * ax + gravity[0] + air.row(i)[0];
      a[1] = plane ? 0.0 : m0 * ay + gravity[1] + air.row(i)[1];  // 2-D: no motion along y
      a[2] = m0 * az + gravity[2] + air.row(i)[2];
      wall_acceleration_[0][i] = m0 * wx;
      wall_acceleration_[1][i] = m0 * wy;
      wall_acceleration_[2][i] = m0 * wz;
    }
  }
}

void SphSolver::sum_wall_force() {
  // Force of the grains on the walls: minus the walls' force on the grains. Summed in
  // fixed blocks, so that the result does not depend on the number of threads.
  const std::size_t n = store_.size();
  const std::size_t blocks = (n + kSumBlock - 1) / kSumBlock;
  std::vector<Eigen::Vector3d> partial(blocks, Eigen::Vector3d::Zero());
#pragma omp parallel for schedule(static)
  for (std::size_t b = 0; b < blocks; ++b)
    for (std::size_t i = b * kSumBlock; i < std::min(n, (b + 1) * kSumBlock); ++i)
      for (int a = 0; a < 3; ++a) partial[b][a] -= settings_.particle_mass_kg * wall_acceleration_[a][i];
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  for (const auto& p : partial) total += p;
  comm_.sum(std::span<double>(total.data(), 3));
  wall_force_N_ = total;
}

void SphSolver::attribute_wall_forces_to_images() {
  // The pair forces of the wall ghosts again, one pair at a time, summed per image (in
  // fixed blocks of particles, as sum_wall_force()).
  const std::size_t n = store_.size(), images = images_.size();
  const double force_per_pair = -settings_.particle_mass_kg * settings_.pair_mass();
  const PairForceConstants constants{-0.5 * settings_.artificial_viscosity_alpha, settings_.artificial_viscosity_beta};
  const std::uint32_t* offsets = neighbours_.offsets.data();
  const std::uint32_t* index = neighbours_.indices.data();
  const std::size_t blocks = (n + kSumBlock - 1) / kSumBlock;
  std::vector<Eigen::Vector3d> partial(blocks * images, Eigen::Vector3d::Zero());
#pragma omp parallel for schedule(dynamic)
  for (std::size_t b = 0; b < blocks; ++b)
    for (std::size_t i = b * kSumBlock; i < std::min(n, (b + 1) * kSumBlock); ++i) {
      const ForceSide<double> pi = scalar_side(points_[i]);
      for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k) {
        const std::uint32_t j = index[k];
        if (j < first_ghost_ || wall_weight_[j] == 0) continue;  // a real particle, a periodic copy or the sentinel
        const double viscosity_factor =
            viscosity_switch_.empty() ? 1.0 : 0.5 * (viscosity_switch_[i] + viscosity_switch_[j]);
        const std::array<double, 3> f = pair_acceleration(pi, &points_[j].x, &points_[j].rho,
                                                          pair_gradient_factor_[k / 8][k % 8], viscosity_factor, constants);
        partial[b * images + ghosts_[j - first_ghost_].image] += force_per_pair * Eigen::Vector3d(f[0], f[1], f[2]);
      }
    }
  image_wall_force_N_.assign(images, Eigen::Vector3d::Zero());
  for (std::size_t b = 0; b < blocks; ++b)
    for (std::size_t g = 0; g < images; ++g) image_wall_force_N_[g] += partial[b * images + g];
}

void SphSolver::evaluate_rates(bool commit, double lagged_update_dt_s) {
  pack_kinematics();
  kinematics_pass();
  if (settings_.deformation_gradient == DeformationGradientMethod::half_sphere) half_sphere_pass();
  if (lagged_update_dt_s > 0) advance_density_and_deformation(lagged_update_dt_s);
  constitutive_pass(commit);
  pack_ghost_stress();
  force_pass();
}

void SphSolver::advance_density_and_deformation(double dt_s) {
  ScopedTimer timer(times_.integration);
  const std::size_t n = store_.size();
  const double m0 = settings_.pair_mass();
  double* rho = store_.component(fields_.bulk_density, 0);
  const ParticleStore::Column F = store_.rows(fields_.deformation_gradient);
  const bool integrate_F = settings_.deformation_gradient == DeformationGradientMethod::rate_integration;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    rho[i] += dt_s * density_rate_[i];  // Eq 16
    points_[i].rho = rho[i];
    points_[i].volume = m0 / rho[i];
    if (integrate_F) {
      double* const Fi = F.row(i);
      const std::array<double, 9> rate = deformation_rate_of(&velocity_gradient_[9 * i], Fi);
      for (int c = 0; c < 9; ++c) Fi[c] += dt_s * rate[c];
    }
  }
}

std::vector<SphSolver::PairPoint> SphSolver::own_pair_points() const {
  const std::size_t n = store_.size();
  std::vector<PairPoint> own(points_.begin(), points_.begin() + std::ptrdiff_t(n));
  for (std::size_t g = 0; g < ghosts_.size(); ++g)
    if (ghosts_[g].source < n) own.push_back(points_[first_ghost_ + g]);
  return own;
}

void SphSolver::refresh_pair_points() {
  if (!neighbour_lists_valid()) rebuild();  // as the next step would: a function of the state alone
  pack_kinematics();
}

void SphSolver::restore_clock_state(const ClockState& c) {
  time_s_ = c.time_s;
  first_dt_ = c.first_time_step_s;
  last_dt_ = c.last_time_step_s;
  lagged_update_dt_ = c.lagged_update_time_step_s;
  steps_ = c.steps;
  rebuild_needed_ = true;
}

void SphSolver::evaluate_current_state() {
  update_smoothing_lengths();
  if (!neighbour_lists_valid()) rebuild();
  evaluate_rates(false);
}

/// Particle i's two limits of the step [s], {courant_number h / (c + |u|),
/// force_time_step_factor sqrt(h / |a|)}, infinite where c + |u| or |a| is 0; a NaN stays a
/// NaN, so that time_step_limit() can name it. The columns are read once per pass.
struct SphSolver::TimeStepLimits {
  const double *h, *c, *v[3], *a;
  double courant_number, force_factor;
  std::pair<double, double> operator()(std::size_t i) const {
    const double speed = std::sqrt(v[0][i] * v[0][i] + v[1][i] * v[1][i] + v[2][i] * v[2][i]);
    const double* const acc = &a[3 * i];
    const double magnitude = std::sqrt(acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2]);
    const double inf = std::numeric_limits<double>::infinity();
    return {c[i] + speed == 0 ? inf : courant_number * h[i] / (c[i] + speed),
            magnitude == 0 ? inf : force_factor * std::sqrt(h[i] / magnitude)};
  }
};

SphSolver::TimeStepLimits SphSolver::time_step_limits() const {
  return {store_.component(fields_.smoothing_length, 0),
          store_.component(fields_.wave_speed, 0),
          {store_.component(fields_.velocity, 0), store_.component(fields_.velocity, 1),
           store_.component(fields_.velocity, 2)},
          acceleration_.data(),
          settings_.courant_number,
          settings_.force_time_step_factor};
}

double SphSolver::courant_time_step() const {
  const std::size_t n = store_.size();
  const TimeStepLimits limits = time_step_limits();
  double dt = std::numeric_limits<double>::infinity();
#pragma omp parallel for schedule(static) reduction(min : dt)
  for (std::size_t i = 0; i < n; ++i) {
    const auto [wave, force] = limits(i);
    dt = std::min({dt, wave, force});
  }
  return comm_.min(dt);
}

SphSolver::TimeStepCensus SphSolver::time_step_census() const {
  const std::size_t n = store_.size();
  const TimeStepLimits limits = time_step_limits();
  TimeStepCensus census;
  census.wave_time_step_s = census.force_time_step_s = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const auto [wave, force] = limits(i);
    census.wave_time_step_s = std::min(census.wave_time_step_s, wave);
    census.force_time_step_s = std::min(census.force_time_step_s, force);
  }
  census.wave_time_step_s = comm_.min(census.wave_time_step_s);
  census.force_time_step_s = comm_.min(census.force_time_step_s);
  for (std::size_t i = 0; i < n; ++i)
    if (limits(i).second < census.wave_time_step_s) ++census.force_limited_particles;
  census.force_limited_particles = comm_.sum(census.force_limited_particles);
  return census;
}

std::string SphSolver::describe_particle(std::size_t i) const {
  const auto value = [&](ParticleStore::FieldId f, int c) { return store_.component(f, c)[i]; };
  return fmt::format(
      "particle {} at ({:.6g}, {:.6g}, {:.6g}) m, velocity ({:.4g}, {:.4g}, {:.4g}) m/s, acceleration |a| {:.4g} m/s^2, "
      "packing {:.4g}, stress xx yy zz xy yz zx ({:.4g}, {:.4g}, {:.4g}, {:.4g}, {:.4g}, {:.4g}) Pa, wave speed {:.4g} m/s",
      i, value(fields_.position, 0), value(fields_.position, 1), value(fields_.position, 2), value(fields_.velocity, 0),
      value(fields_.velocity, 1), value(fields_.velocity, 2),
      std::sqrt(acceleration_[3 * i] * acceleration_[3 * i] + acceleration_[3 * i + 1] * acceleration_[3 * i + 1] +
                acceleration_[3 * i + 2] * acceleration_[3 * i + 2]),
      value(fields_.bulk_density, 0) / settings_.particle_density_kg_per_m3, value(fields_.stress, 0),
      value(fields_.stress, 1), value(fields_.stress, 2), value(fields_.stress, 3), value(fields_.stress, 4),
      value(fields_.stress, 5), value(fields_.wave_speed, 0));
}

std::string SphSolver::time_step_limit() const {
  const std::size_t n = store_.size();
  const TimeStepLimits limits = time_step_limits();
  double dt = std::numeric_limits<double>::infinity();
  std::size_t limiting = n;
  bool by_force = false;
  for (std::size_t i = 0; i < n; ++i) {
    const auto [wave, force] = limits(i);
    // A non-finite limit is the limit: it is what went wrong.
    if (!(wave >= dt) || !std::isfinite(wave)) dt = wave, limiting = i, by_force = false;
    if (!(force >= dt) || std::isnan(force)) dt = force, limiting = i, by_force = true;
    if (!std::isfinite(dt)) break;
  }
  if (limiting == n) return "no particle limits the step";
  return fmt::format("the step is set by the {} of {}",
                     by_force ? "acceleration (dt <= force_time_step_factor sqrt(h / |a|))"
                              : "wave speed and speed (dt <= courant_number h / (c + |u|))",
                     describe_particle(limiting));
}

std::string SphSolver::global_time_step_limit(double dt_s) const {
  if (!comm_.distributed()) return time_step_limit();
  // The rank whose own limit is the step (a NaN step: the rank with the NaN) tells.
  const double own = [&] {
    const std::size_t n = store_.size();
    const TimeStepLimits limits = time_step_limits();
    double dt = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      const auto [wave, force] = limits(i);
      if (std::isnan(wave) || std::isnan(force)) return std::numeric_limits<double>::quiet_NaN();
      dt = std::min({dt, wave, force});
    }
    return dt;
  }();
  const bool mine = std::isnan(dt_s) ? std::isnan(own) : own == dt_s;
  const int teller = comm_.lowest_rank_where(mine);
  return teller < 0 ? "no particle limits the step" : comm_.broadcast(mine ? time_step_limit() : std::string(), teller);
}

void SphSolver::evaluate_diagnostics_of_state() {
  evaluate_current_state();
  last_courant_dt_ = courant_time_step();
  last_report_ = BoundaryStepReport{};
}

std::pair<double, std::string> SphSolver::startable_time_step() {
  evaluate_current_state();
  const double dt = courant_time_step();
  return {dt, global_time_step_limit(dt)};
}

void SphSolver::midpoint_rk2_update(double dt) {
  const std::size_t n = store_.size();
  const auto x = vector_columns(store_, fields_.position), v = vector_columns(store_, fields_.velocity);
  double* rho = store_.component(fields_.bulk_density, 0);
  const ParticleStore::Column F = store_.rows(fields_.deformation_gradient);
  const bool integrate_F = settings_.deformation_gradient == DeformationGradientMethod::rate_integration;
  {
    ScopedTimer timer(times_.integration);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      for (int a = 0; a < 3; ++a) {
        position_n_[a][i] = x[a][i];
        velocity_n_[a][i] = v[a][i];
        x[a][i] += 0.5 * dt * v[a][i];
        v[a][i] += 0.5 * dt * acceleration_[3 * i + a];
      }
      density_n_[i] = rho[i];
      rho[i] += 0.5 * dt * density_rate_[i];
      if (integrate_F)
        for (int c = 0; c < 9; ++c) {
          deformation_gradient_n_[9 * i + c] = F.row(i)[c];
          F.row(i)[c] += 0.5 * dt * deformation_rate_[9 * i + c];
        }
    }
  }
  // h follows rho_b once a step: over half a step it changes by a part in 1e6.
  evaluate_rates(false);
  {
    ScopedTimer timer(times_.integration);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      for (int a = 0; a < 3; ++a) {
        x[a][i] = position_n_[a][i] + dt * v[a][i];
        v[a][i] = velocity_n_[a][i] + dt * acceleration_[3 * i + a];
      }
      rho[i] = density_n_[i] + dt * density_rate_[i];
      if (integrate_F)
        for (int c = 0; c < 9; ++c) F.row(i)[c] = deformation_gradient_n_[9 * i + c] + dt * deformation_rate_[9 * i + c];
    }
  }
}

void SphSolver::leapfrog_update(double dt) {
  ScopedTimer timer(times_.integration);
  const std::size_t n = store_.size();
  const auto x = vector_columns(store_, fields_.position), v = vector_columns(store_, fields_.velocity);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      position_n_[a][i] = x[a][i];  // the boundary's previous_position_m
      v[a][i] += dt * acceleration_[3 * i + a];
      x[a][i] += dt * v[a][i];
    }
}

double SphSolver::step(double time_to_sync_s) {
  const bool leapfrog = settings_.integrator == Integrator::leapfrog;
  update_smoothing_lengths();
  if (!neighbour_lists_valid()) rebuild();
  const std::size_t n = store_.size();  // after the rebuild, which migrates particles between ranks
  // Non-zero only after a leapfrog step (a checkpoint of a leapfrog run, too).
  evaluate_rates(true, lagged_update_dt_);
  lagged_update_dt_ = 0;
  const double courant_dt = courant_time_step();
  last_courant_dt_ = courant_dt;
  const double dt = time_to_sync_s <= courant_dt ? time_to_sync_s
                    : std::isfinite(time_to_sync_s) ? time_to_sync_s / std::ceil(time_to_sync_s / courant_dt)
                                                    : courant_dt;
  if (!std::isfinite(dt) || dt <= 0)
    throw InstabilityError(fmt::format("time step is {} s at t = {:.6f} s (step {}): {}", dt, time_s_, steps_,
                                       global_time_step_limit(courant_dt)));
  if (first_dt_ == 0) first_dt_ = courant_dt;
  // A step that has fallen by three orders of magnitude, or below the floor, would take the
  // run hours to go nowhere: it stops here, with the particle that sets the step.
  if (courant_dt < 1e-3 * first_dt_ || courant_dt < settings_.min_time_step_s)
    throw InstabilityError(fmt::format(
        "time step collapsed to {:.3e} s at t = {:.6f} s (step {}; the first step was {:.3e} s, the floor "
        "sph.min_time_step_s is {:.3g} s): {}. A force that grows without bound sets such a step (a stress the law "
        "cannot bound, grains driven into a wall); it is in snapshots/failed.vtu. A smaller courant_number only "
        "delays it (docs/model.md, the infinitesimal strain's rotation)",
        courant_dt, time_s_, steps_, first_dt_, settings_.min_time_step_s, global_time_step_limit(courant_dt)));

  if (leapfrog) {
    leapfrog_update(dt);
    lagged_update_dt_ = dt;
  } else {
    midpoint_rk2_update(dt);
  }
  if (damping_time_s_ > 0) {
    ScopedTimer timer(times_.integration);
    const auto v = vector_columns(store_, fields_.velocity);
    const double factor = std::exp(-dt / damping_time_s_);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) v[a][i] *= factor;
  }
  {
    ScopedTimer timer(times_.boundary);
    // The boundary acts on fixed blocks of particles, concurrently; their reports are
    // summed in block order, so that they do not depend on the number of threads.
    ParticleView all = particle_view();
    all.time_step_s = dt;
    const std::size_t blocks = (n + kSumBlock - 1) / kSumBlock;
    std::vector<BoundaryStepReport> reports(blocks);
#pragma omp parallel for schedule(static)
    for (std::size_t b = 0; b < blocks; ++b) {
      ParticleView view = all.block(b * kSumBlock, std::min(n, (b + 1) * kSumBlock) - b * kSumBlock);
      reports[b] = boundary_.after_step(view);
    }
    last_report_ = BoundaryStepReport{};
    for (const BoundaryStepReport& report : reports) add_report(report, last_report_);
    sum_report_over_ranks(last_report_, comm_);
  }
  time_s_ += dt;
  last_dt_ = dt;
  ++steps_;
  check_health("after the step");
  return dt;
}

Eigen::Vector3d SphSolver::wall_friction_force_N() const {
  Eigen::Vector3d loss = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& patch : last_report_.friction_velocity_loss_m_per_s) loss += patch;
  return last_dt_ > 0 ? Eigen::Vector3d(settings_.particle_mass_kg / last_dt_ * loss) : Eigen::Vector3d::Zero();
}

double SphSolver::kinetic_energy_J() const {
  const std::size_t n = store_.size();
  double sum = 0;
  for (int a = 0; a < 3; ++a) {
    const double* u = store_.component(fields_.velocity, a);
    for (std::size_t i = 0; i < n; ++i) sum += u[i] * u[i];
  }
  return 0.5 * settings_.particle_mass_kg * comm_.sum(sum);
}

double SphSolver::max_speed_m_per_s() const {
  const std::size_t n = store_.size();
  const double* v[3] = {store_.component(fields_.velocity, 0), store_.component(fields_.velocity, 1),
                        store_.component(fields_.velocity, 2)};
  double m2 = 0;
  for (std::size_t i = 0; i < n; ++i) m2 = std::max(m2, v[0][i] * v[0][i] + v[1][i] * v[1][i] + v[2][i] * v[2][i]);
  return std::sqrt(comm_.max(m2));
}

void SphSolver::check_health(const char* where) const {
  const std::string problem = health_problem(where);
  const int teller = comm_.lowest_rank_where(!problem.empty());
  if (teller >= 0) throw InstabilityError(comm_.broadcast(problem, teller));
}

std::string SphSolver::health_problem(const char* where) const {
  const std::size_t n = store_.size();
  const double* x[3] = {store_.component(fields_.position, 0), store_.component(fields_.position, 1),
                        store_.component(fields_.position, 2)};
  const double* v[3] = {store_.component(fields_.velocity, 0), store_.component(fields_.velocity, 1),
                        store_.component(fields_.velocity, 2)};
  const double* rho = store_.component(fields_.bulk_density, 0);
  const double tolerance = skin_m_ + 1e-9;
  static const char* axis_name[3] = {"x", "y", "z"};
  const Eigen::Vector3d lo = settings_.domain_min_m.array() - tolerance, hi = settings_.domain_max_m.array() + tolerance;
  std::size_t first_bad = n;
#pragma omp parallel for schedule(static) reduction(min : first_bad)
  for (std::size_t i = 0; i < n; ++i) {
    bool ok = rho[i] > 0 && std::isfinite(rho[i]) && std::isfinite(v[0][i]) && std::isfinite(v[1][i]) &&
              std::isfinite(v[2][i]);
    for (int a = 0; a < 3; ++a) ok = ok && x[a][i] >= lo[a] && x[a][i] <= hi[a];  // false for NaN too
    if (!ok) first_bad = std::min(first_bad, i);
  }
  for (std::size_t i = first_bad; i < n && i == first_bad; ++i) {
    const bool finite = std::isfinite(x[0][i]) && std::isfinite(x[1][i]) && std::isfinite(x[2][i]) &&
                        std::isfinite(v[0][i]) && std::isfinite(v[1][i]) && std::isfinite(v[2][i]) &&
                        std::isfinite(rho[i]);
    if (!finite || rho[i] <= 0) {
      const bool state_finite = std::isfinite(x[0][i]) && std::isfinite(x[1][i]) && std::isfinite(x[2][i]) &&
                                std::isfinite(v[0][i]) && std::isfinite(v[1][i]) && std::isfinite(v[2][i]);
      const std::string tripped =
          !state_finite ? "its position or velocity is not finite"
          : std::isfinite(rho[i]) ? fmt::format("its bulk density fell to {:.6g} kg/m^3 (not > 0)", rho[i])
                                  : "its bulk density is not finite";
      const std::string remedy =
          !state_finite
              ? "an acceleration overflowed in one step: a force diverged (the stress above, or a wall's); the step "
                "before was {:.3e} s, so the force grew within a step rather than the step being too long"
              : "the continuity equation (Eq 16) emptied its volume in one step: its neighbours converge or part "
                "faster than the step of {:.3e} s resolves, which follows a stress the law could not bound; a smaller "
                "courant_number helps only if series.csv shows the step had not been falling";
      return fmt::format("{} at t = {:.6f} s (step {}): {}; {}. {}", where, time_s_, steps_, tripped,
                         describe_particle(i), fmt::format(fmt::runtime(remedy), last_dt_));
    }
    for (int a = 0; a < 3; ++a) {
      if (x[a][i] < settings_.domain_min_m[a] - tolerance || x[a][i] > settings_.domain_max_m[a] + tolerance)
        return fmt::format(
            "{} at t = {:.6f} s (step {}): it left the domain through the {} {} face; {}. A particle leaves only "
            "through a face without a wall or by crossing a wall within one step (the step was {:.3e} s): give "
            "that face a wall or move it out of the grains' way, or find the force that threw the particle (its "
            "stress above, or a wall's)",
            where, time_s_, steps_, x[a][i] < settings_.domain_min_m[a] ? "lower" : "upper", axis_name[a],
            describe_particle(i), last_dt_);
    }
  }
  return {};
}

}  // namespace grainflow
