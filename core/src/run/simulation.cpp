#include "simulation.hpp"

#include "bed.hpp"
#include "geometry_builder.hpp"
#include "input_error.hpp"
#include "model_factory.hpp"
#include "replicate.hpp"
#include "sampler.hpp"
#include "sph_settings.hpp"
#include "summary.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <limits>
#include <memory>
#include <set>

extern "C" const char* grainflow_git_revision;

namespace grainflow {

namespace fs = std::filesystem;
using nlohmann::json;

const char* git_revision() { return grainflow_git_revision; }

Simulation::Simulation(const ResolvedCase& resolved, std::size_t bed_particles_at_most, const Communicator& ranks)
    : resolved_(resolved) {
  const json& c = resolved_.config;
  geometry_ = build_geometry(c["geometry"], c["dimensions"].get<int>(), resolved_.source);
  check_plane_case();
  create_models(ranks);
  const SphSettings settings = sph_settings(c, geometry_, law_->default_stabilisation());
  spdlog::info("stabilisation: {} ({})", stabilisation_name(settings.stabilisation),
               c["sph"].contains("stabilisation") ? "the case's" : "the law's default");
  try {
    solver_ = std::make_unique<SphSolver>(settings, *law_, *boundary_, store_);
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: /constitutive: {}", resolved_.source, e.what()));
  }
  if (air_) exchange_ = std::make_unique<GrainAirExchange>(*air_, *drag_, *boundary_, context_);
  observers_ = std::make_unique<ObserverSet>(resolved_, context_, series_columns(bool(air_)), summary_keys());
  build_observer_view();
  read_events();
  // Each rank lists and adds only its share of the lattice (of the sample's, for `check`), so
  // that no rank holds every particle's position or state.
  BedLattice share = bed_lattice(c["bed"], geometry_, resolved_.source, [&](std::size_t particles) {
    const auto [first, last] = GrainDecomposition::own_block(std::min(particles, bed_particles_at_most), ranks);
    return BedShare{first, last - first};
  });
  bed_particle_count_ = share.particle_count;
  jitter_lattice(share.positions, c["run"]["seed"].get<std::uint64_t>(),
                 c["run"]["perturbation"]["lattice_jitter_fraction"].get<double>() * c["bed"]["spacing_m"].get<double>(),
                 geometry_.dimensions, share.first_particle);
  solver_->add_particles(share.positions, c["bed"]["packing_fraction"].get<double>() * settings.particle_density_kg_per_m3,
                         share.first_particle);
  solver_->distribute(ranks, SphSolver::Holding::own_share);
}

Simulation::~Simulation() {
  observers_.reset();
  exchange_.reset();  // before the models they refer to
  solver_.reset();
}

/// 2-D (docs/model.md section 9): the plane x-z, one layer of particles on the mid-plane
/// in y, each standing for the domain's whole depth.
void Simulation::check_plane_case() const {
  const json& c = resolved_.config;
  if (c["dimensions"] != 2) return;
  if (c["gravity_m_per_s2"][1].get<double>() != 0)
    throw InputError(fmt::format("{}: /gravity_m_per_s2/1: expected 0 with \"dimensions\": 2 (the plane x-z), "
                                 "found {} m/s^2",
                                 resolved_.source, c["gravity_m_per_s2"][1].get<double>()));
  if (c["sph"]["deformation_gradient"] == "half_sphere")
    throw InputError(fmt::format("{}: /sph/deformation_gradient: expected \"rate_integration\" with "
                                 "\"dimensions\": 2 (the half-sphere estimator of Appendix A is three-dimensional), "
                                 "found \"half_sphere\"",
                                 resolved_.source));
}

void Simulation::create_models(const Communicator& ranks) {
  const json& c = resolved_.config;
  const std::string& source = resolved_.source;
  const double rho_p = c["material"]["particle_density_kg_per_m3"];
  context_.dimensions = c["dimensions"];
  context_.particle_diameter_m = c["material"]["particle_diameter_m"];
  context_.particle_density_kg_per_m3 = rho_p;
  const json& g = c["gravity_m_per_s2"];
  context_.gravity_m_per_s2 = {g[0].get<double>(), g[1].get<double>(), g[2].get<double>()};
  context_.geometry = &geometry_;
  context_.initial_spacing_m = c["bed"]["spacing_m"];
  context_.initial_bulk_density_kg_per_m3 = c["bed"]["packing_fraction"].get<double>() * rho_p;
  context_.with_air = bool(resolved_.air);
  context_.case_directory = fs::absolute(resolved_.file).parent_path().string();
  context_.ranks = ranks.size();
  context_.rank = ranks.rank();
  context_.mpi_communicator = ranks.mpi_handle();
  context_.log_info = [](std::string_view m) { spdlog::info("{}", m); };
  context_.log_warning = [](std::string_view m) { spdlog::warn("{}", m); };
  const auto build = [&](const ModelChoice& choice, auto* kind) {
    ModelContext context = context_;
    context.name = choice.name;
    return create_model<std::remove_pointer_t<decltype(kind)>>(choice, context, source);
  };
  law_ = build(resolved_.constitutive, static_cast<ConstitutiveLaw*>(nullptr));
  check_law_accepts_solver();
  boundary_ = build(resolved_.boundary, static_cast<Boundary*>(nullptr));
  if (bool(resolved_.drag) != bool(resolved_.air))
    throw InputError(fmt::format("{}: {}: expected {} model too (the air and the drag come together; both absent is a "
                                 "vacuum), found none",
                                 source, resolved_.air ? "/drag" : "/air", resolved_.air ? "a drag" : "an air"));
  if (resolved_.air) {
    drag_ = build(*resolved_.drag, static_cast<DragLaw*>(nullptr));
    air_ = build(*resolved_.air, static_cast<AirSolver*>(nullptr));
  }
  context_.name.clear();
}

/// A law may refuse a choice of SPH method it cannot give sound results with
/// (ConstitutiveLaw::refuse); the run then stops here, before it writes anything.
void Simulation::check_law_accepts_solver() const {
  const json& sph = resolved_.config["sph"];
  const SolverChoices choices{sph["integrator"], sph["courant_number"], sph["deformation_gradient"]};
  const std::optional<Refusal> refusal = law_->refuse(choices);
  if (!refusal) return;
  throw InputError(fmt::format("{}: /sph/{}: expected {} with the constitutive law \"{}\", found {}: {}",
                               resolved_.source, refusal->sph_key, refusal->expected,
                               resolved_.constitutive.plugin->manifest->name, sph.value(refusal->sph_key, json()).dump(),
                               refusal->reason));
}

void Simulation::read_events() {
  const json& events = resolved_.config["run"]["events"];
  for (std::size_t e = 0; e < events.size(); ++e) {
    const std::string wall = events[e]["remove_wall"];
    const int patch = geometry_.find(wall);
    if (patch < 0 || !geometry_.patches[std::size_t(patch)].removable) {
      std::string names;
      for (const Patch& p : geometry_.patches)
        if (p.removable) names += (names.empty() ? "" : ", ") + p.name;
      throw InputError(fmt::format("{}: /run/events/{}/remove_wall: expected a removable patch of the geometry ({}), "
                                   "found \"{}\"",
                                   resolved_.source, e, names.empty() ? "it has none" : "one of " + names, wall));
    }
    events_.push_back(Event{events[e]["time_s"].get<double>(), wall});
  }
  std::sort(events_.begin(), events_.end(), [](const Event& a, const Event& b) { return a.time_s < b.time_s; });
}

json Simulation::plugins() const {
  json list = json::array();
  for (const ModelChoice* choice : resolved_.models()) {
    const PluginManifest* m = choice->plugin->manifest;
    list.push_back({{"kind", kind_name(m->kind)}, {"name", m->name}, {"version", m->version},
                    {"file", choice->plugin->file.string()}, {"sha256", choice->plugin->sha256}});
  }
  return list;
}

void Simulation::warn_unoptimised_plugins() const {
  std::set<fs::path> warned;
  for (const ModelChoice* choice : resolved_.models()) {
    const LoadedPlugin& plugin = *choice->plugin;
    if (plugin.optimised || !warned.insert(plugin.file).second) continue;
    spdlog::warn("plugin library {} ({} \"{}\") was built without optimisation (__OPTIMIZE__ not defined: no -O1, "
                 "-O2 or -O3), so it may run many times slower (a law built so took 75 times as long); rebuild it with "
                 "-DCMAKE_BUILD_TYPE=Release, or with no build type, which grainflow_add_plugin builds optimised",
                 plugin.file.string(), kind_name(plugin.manifest->kind), plugin.manifest->name);
  }
}

CheckpointInfo Simulation::restore(const fs::path& file) {
  std::vector<std::string> missing, ignored;
  // On many ranks every rank reads a whole checkpoint and keeps its share, or its share of the
  // pieces of one written on many ranks (whose particles go to their ranks at the first step).
  const Communicator& ranks = solver_->communicator();
  bool in_pieces = false;
  const std::size_t case_particles = ranks.sum(solver_->store().size());
  const CheckpointInfo info = read_checkpoint_share(file, solver_->store(), ranks.rank(), ranks.size(), case_particles,
                                                    missing, ignored, in_pieces);
  if (in_pieces && ranks.sum(solver_->store().size()) != case_particles)
    throw std::logic_error("the ranks read another number of particles than the checkpoint's pieces list");
  // A checkpoint from before the particles' ids (one read whole): the ids of its order.
  if (const auto id = std::find(missing.begin(), missing.end(), "particle_id"); id != missing.end() && !in_pieces) {
    double* ids = solver_->store().component(solver_->fields().particle_id, 0);
    for (std::size_t i = 0; i < solver_->store().size(); ++i) ids[i] = double(i);
    missing.erase(id);
  }
  solver_->distribute(ranks, in_pieces ? SphSolver::Holding::own_share : SphSolver::Holding::every_particle);
  if (info.dimensions != solver_->settings().dimensions)
    throw InputError(fmt::format("{}: expected a checkpoint of a {}-D case, found one written by a {}-D case",
                                 file.string(), solver_->settings().dimensions, info.dimensions));
  if (std::abs(info.particle_mass_kg - solver_->settings().particle_mass_kg) > 1e-12 * info.particle_mass_kg)
    throw InputError(fmt::format("{}: expected particles of the case's mass {} kg (from its bed), found {} kg; the "
                                 "checkpoint was written for another bed",
                                 file.string(), solver_->settings().particle_mass_kg, info.particle_mass_kg));
  for (const auto& name : missing)
    spdlog::warn("{}: no field \"{}\" in the checkpoint; it starts from its initial value", file.string(), name);
  for (const auto& name : ignored)
    spdlog::warn("{}: the checkpoint's field \"{}\" is not used by this case", file.string(), name);
  if (info.plugins != plugins())
    spdlog::info("{}: written by the plugins {}; this run uses {}", file.string(), info.plugins.dump(),
                 plugins().dump());
  solver_->restore_clock_state(info.clock);
  for (const auto& wall : info.removed_walls) {
    const int patch = geometry_.find(wall);
    if (patch < 0 || !geometry_.patches[std::size_t(patch)].removable)
      throw InputError(fmt::format("{}: expected the removed patches to be removable patches of the case's geometry, "
                                   "found \"{}\"",
                                   file.string(), wall));
    remove_patch(std::size_t(patch));
    for (auto& e : events_)
      if (e.remove_wall == wall) e.done = true;
  }
  observers_->restore_state(info.observers, observer_view(), file);
  // A vacuum's checkpoint starts the air at rest; an air run's goes on with its air.
  if (exchange_ && !info.air_state.empty()) exchange_->restore_state(info.air_state);
  else if (exchange_) exchange_->start_at(solver_->time_s());
  return info;
}

void Simulation::refuse_unrunnable_start() {
  const auto [dt, why] = solver_->startable_time_step();
  const double floor = solver_->settings().min_time_step_s;
  if (!(std::isfinite(dt) && dt >= floor))
    throw InputError(fmt::format("{}: /sph/min_time_step_s: expected a first time step of at least {:.3g} s, found {:.3g} "
                                 "s; {} (the case's spacing, densities, gravity or the law's moduli make it so)",
                                 resolved_.source, floor, dt, why));
}

ArtificialViscosityEstimate Simulation::artificial_viscosity_estimate() const {
  const json& bed = resolved_.config["bed"];
  const double bed_height_m = bed["counts"][2].get<double>() * bed["spacing_m"].get<double>();
  return estimate_artificial_viscosity(*solver_, bed_height_m, context_.particle_diameter_m);
}

CheckpointInfo Simulation::checkpoint_info() const {
  CheckpointInfo info;
  info.clock = solver_->clock_state();
  info.removed_walls = removed_patches_;
  info.plugins = plugins();
  info.particle_mass_kg = solver_->settings().particle_mass_kg;
  info.dimensions = solver_->settings().dimensions;
  info.observers = observers_->save_state();
  if (exchange_) info.air_state = exchange_->save_state();
  return info;
}

void Simulation::remove_patch(std::size_t patch) {
  geometry_.removed[patch] = true;
  removed_patches_.push_back(geometry_.patches[patch].name);
  boundary_->geometry_changed();
  if (air_) air_->geometry_changed();
  solver_->invalidate_neighbours();
}

std::vector<std::string> Simulation::apply_due_events() {
  std::vector<std::string> removed;
  for (auto& e : events_) {
    if (e.done || solver_->time_s() < e.time_s) continue;
    remove_patch(std::size_t(geometry_.find(e.remove_wall)));
    removed.push_back(e.remove_wall);
    e.done = true;
  }
  return removed;
}

void Simulation::restart_clock() {
  solver_->set_time_s(0.0);
  if (exchange_) exchange_->start_at(0.0);
}

void Simulation::start_measurements() { observers_->start(observer_view()); }

void Simulation::build_observer_view() {
  const json& grid = resolved_.config["output"]["grid"];
  output_grid_.cell_size_m = grid["cell_size_m"];
  output_grid_.origin_m = geometry_.domain_min_m;
  for (int a = 0; a < 3; ++a)
    output_grid_.cells[a] = std::max(
        1, int(std::lround((geometry_.domain_max_m[a] - output_grid_.origin_m[a]) / output_grid_.cell_size_m)));
  solver_->set_attribute_wall_forces(observers_->uses_patch_forces());
  view_.geometry = &geometry_;
  view_.particle_mass_kg = solver_->settings().particle_mass_kg;
  if (exchange_) {
    air_view_ = AirView{&exchange_->air(), exchange_->solid_fraction()};
    view_.air = &*air_view_;
  }
  // The particle fields at a point: the interpolation over real particles and ghosts is
  // built on the first sample asked for in this view. On many ranks each rank interpolates
  // over its own particles and their ghosts, and the sampler adds up the ranks' parts.
  const auto sampler = [this]() -> const ParticleSampler& {
    if (!view_cache_.sampler) {
      solver_->refresh_pair_points();
      const Communicator& ranks = solver_->communicator();
      if (ranks.distributed()) view_cache_.own_points = solver_->own_pair_points();
      view_cache_.sampler = std::make_unique<ParticleSampler>(
          ranks.distributed() ? std::span<const SphSolver::PairPoint>(view_cache_.own_points) : solver_->pair_points(),
          solver_->settings(), ranks);
    }
    return *view_cache_.sampler;
  };
  view_.sample = [sampler](const Eigen::Vector3d& x) { return sampler().at(x); };
  view_.samples = [sampler](std::span<const Eigen::Vector3d> xs) { return sampler().at_many(xs); };
  view_.ranks.sum = [this](std::span<double> values) { solver_->communicator().sum(values); };
  view_.ranks.min = [this](std::span<double> values) { solver_->communicator().min(values); };
  view_.ranks.max = [this](std::span<double> values) { solver_->communicator().max(values); };
  view_.ranks.gather = [this](std::span<const double> mine) { return solver_->communicator().gather_all(mine); };
  view_.grid = [this, sampler]() -> const FieldGrid& {
    if (!view_cache_.grid) view_cache_.grid = sample_grid(sampler(), output_grid_);
    return *view_cache_.grid;
  };
  view_.patch_force_N = [this]() -> const std::vector<Eigen::Vector3d>& {
    if (!view_cache_.patch_force_N) compute_patch_forces(view_cache_.patch_force_N.emplace());
    return *view_cache_.patch_force_N;
  };
}

const ObserverView& Simulation::observer_view() {
  view_.time_s = solver_->time_s();
  view_.steps = solver_->step_count();
  view_.particles = solver_->particle_view();
  view_.total_mass_kg = solver_->total_mass_kg();
  view_.ranks.ranks = solver_->communicator().size();
  if (exchange_) air_view_->solid_fraction = exchange_->solid_fraction();
  view_cache_ = ViewCache{};
  return view_;
}

/// The wall ghosts' forces per image, shared among the image's patches (an image composed
/// at an edge or corner: each patch its component along the patch's normal, and an equal
/// share of the rest), plus each patch's friction in the last step, m0 loss / dt.
void Simulation::compute_patch_forces(std::vector<Eigen::Vector3d>& force_N) const {
  force_N.assign(geometry_.patches.size(), Eigen::Vector3d::Zero());
  if (solver_->step_count() == 0) return;
  const std::vector<GhostImage>& images = solver_->ghost_images();
  const std::vector<Eigen::Vector3d>& image_force = solver_->image_wall_force_N();
  for (std::size_t g = 0; g < image_force.size() && g < images.size(); ++g) {
    if (!images[g].exerts_wall_force) continue;
    std::array<std::size_t, 3> patches{};
    std::size_t count = 0;
    for (const int p : images[g].wall_patches)
      if (p >= 0 && std::size_t(p) < force_N.size()) patches[count++] = std::size_t(p);
    Eigen::Vector3d rest = image_force[g];
    for (std::size_t k = 0; k < count; ++k) {
      const Eigen::Vector3d& normal = geometry_.patches[patches[k]].normal;
      const Eigen::Vector3d along = count == 1 ? image_force[g] : Eigen::Vector3d(image_force[g].dot(normal) * normal);
      force_N[patches[k]] += along;
      rest -= along;
    }
    for (std::size_t k = 0; k < count; ++k) force_N[patches[k]] += rest / double(count);
  }
  // On many ranks each rank's image forces are the wall ghosts' pair forces on its own
  // particles: the patches' sums over ranks are the one-rank sums. The friction's report is
  // already global.
  static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double));
  if (solver_->communicator().distributed() && !force_N.empty())
    solver_->communicator().sum(std::span<double>(force_N.front().data(), 3 * force_N.size()));
  const auto& loss = solver_->last_boundary_report().friction_velocity_loss_m_per_s;
  const double dt = solver_->last_time_step_s();
  for (std::size_t p = 0; p < loss.size() && p < force_N.size() && dt > 0; ++p)
    force_N[p] += solver_->settings().particle_mass_kg / dt * loss[p];
}

double Simulation::step() {
  double max_dt = std::numeric_limits<double>::infinity();
  if (exchange_) {
    if (solver_->time_s() >= exchange_->next_exchange_time_s() - 1e-12)
      exchange_->exchange(*solver_, solver_->fields().air_acceleration);
    max_dt = exchange_->next_exchange_time_s() - solver_->time_s();
  }
  return solver_->step(max_dt);
}

}  // namespace grainflow
