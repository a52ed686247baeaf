#include "projection_solver.hpp"

#include "tridiagonal.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace grainflow::projection {

const char* const kParameterSchema = R"json({
  "type": "object",
  "properties": {
    "cell_size_m": {"type": "number", "unit": "m", "default": 0.00125, "exclusiveMinimum": 0,
      "description": "Edge of the cubic cells; the domain must hold a whole number of them along every axis (paper, Table 1: 1.25 mm, 80 x 4 x 200 cells)."},
    "pressure_Pa": {"type": "number", "unit": "Pa", "default": 101325, "exclusiveMinimum": 0,
      "description": "Ambient pressure P0; the solver's pressure is the gauge pressure P - P0 (paper: 1 atm, and 10 Pa for the low-pressure runs)."},
    "temperature_K": {"type": "number", "unit": "K", "default": 293, "exclusiveMinimum": 0,
      "description": "Gas temperature T (model-notes section 3: 20 C)."},
    "specific_gas_constant_J_per_kg_K": {"type": "number", "unit": "J/(kg K)", "default": 287, "exclusiveMinimum": 0,
      "description": "R of the ideal gas, density rho = P0 / (R T) (air: 287)."},
    "viscosity_Pa_s": {"type": "number", "unit": "Pa s", "default": 1.81e-5, "exclusiveMinimum": 0,
      "description": "Dynamic viscosity mu of the gas (air at 20 C; independent of pressure)."},
    "courant_number": {"type": "number", "unit": "1", "default": 0.25, "exclusiveMinimum": 0, "maximum": 1,
      "description": "Largest max|u| dt / cell_size_m the step allows. Heun's method with central convection is only kept stable by viscosity and needs a small value."},
    "viscous_number": {"type": "number", "unit": "1", "default": 0.125, "exclusiveMinimum": 0, "maximum": 0.16666666666666666,
      "description": "Largest (mu / rho) dt / cell_size_m^2 the step allows with explicit viscous diffusion; explicit second-order diffusion with Heun's method is stable up to 1/6 in 3-D. Not used with implicit viscous diffusion."},
    "viscous_diffusion": {"type": "string", "enum": ["explicit", "implicit"], "default": "explicit",
      "description": "explicit: the viscous term by Heun's method, the step bounded by viscous_number. implicit: the viscous term and the drag by backward Euler in delta form with approximate factorisation (one tridiagonal solve per axis and velocity component), which lifts that bound; for thin air, whose mu / rho (0.15 m^2/s at 10 Pa) bounds the explicit step to 1.3e-6 s on 1.25 mm cells (viscous_number 0.125)."},
    "compressible": {"type": "boolean", "default": false,
      "description": "false: incompressible air, Eq 19 (the paper). true: an isothermal ideal gas, d(rho Phi)/dt + div(rho Phi u) = 0 with rho = (P0 + p) / (R T), for thin air, where the gauge pressure is not small against the ambient (10 Pa); the momentum equation keeps the ambient density."},
    "grain_displacement": {"type": "boolean", "default": true,
      "description": "true: the gas's mass balance counts the volume the grains take up or leave, div(Phi u) = -dPhi/dt (Eq 19), so that a bin filling with grains pushes its air out. false: an ablation, div(Phi u) = 0 (dPhi/dt left out of the mass balance, and of the compressible gas's storage): the grains move through the gas without displacing it, and only the drag moves it."},
    "max_time_step_s": {"type": "number", "unit": "s", "default": 2e-4, "exclusiveMinimum": 0,
      "description": "Upper bound of the step, also for air at rest (2e-4 s: the coarse hopper in air gives the same Q, stream widths and S_pz as with 1e-4 s, docs/performance.md)."},
    "pressure_tolerance": {"type": "number", "unit": "1", "default": 1e-8, "exclusiveMinimum": 0, "exclusiveMaximum": 1,
      "description": "The pressure iterations stop when no cell keeps a divergence error |div(Phi u) + dPhi/dt| above this fraction of the largest divergence the projection removes (max-norm residual of the pressure equation over its right-hand side)."},
    "pressure_solver": {"type": "string", "enum": ["multigrid", "hypre"], "default": "multigrid",
      "description": "The solver of the pressure equation. multigrid: conjugate gradients with grainflow's geometric multigrid over the whole grid, on every rank alike (threads share its loops). hypre: conjugate gradients with hypre's PFMG multigrid, the grid's cells divided among the ranks (needs MPI: a run started by mpirun or srun, one rank included); on the paper's 64,000 cells it is slower than the multigrid on 2 ranks (docs/performance.md)."},
    "max_pressure_iterations": {"type": "integer", "unit": "1", "default": 200, "minimum": 1, "maximum": 1000000,
      "description": "Conjugate-gradient iterations allowed per pressure solve; more leave a warning in the log."},
    "patches": {"type": "object", "default": {}, "description": "Treatment per patch name (a face such as \"z_max\" or a patch of the geometry); a patch not named here gets the treatment its type implies: wall no_slip, symmetry slip, open open, periodic periodic. A patch inside the domain blocks every cell face whose two cell centres lie on either side of it (a staircase that no air crosses).",
      "additionalProperties": {"type": "object", "properties": {
        "treatment": {"type": "string", "enum": ["no_slip", "slip", "open"],
          "description": "no_slip: no flow through, the air sticks (moving with wall_velocity_m_per_s); slip: no flow through, no tangential stress; open (faces of the domain only): ambient pressure, zero normal gradient of the velocity, air enters or leaves.",
          "absent": "the patch's type"},
        "wall_velocity_m_per_s": {"type": "array", "unit": "m/s", "minItems": 3, "maxItems": 3, "items": {"type": "number"},
          "description": "A no_slip face of the domain moving along itself (a lid).", "absent": "at rest"}
      }}}
  }
})json";

namespace {

using nlohmann::json;

constexpr const char* kFaceNames[6] = {"x_min", "x_max", "y_min", "y_max", "z_min", "z_max"};
constexpr char kAxisNames[3] = {'x', 'y', 'z'};
/// Tolerance, in cells, for a length to be a whole number of cells or a plane to be on the grid.
constexpr double kGridTolerance = 1e-6;
constexpr std::uint8_t kFourthOrder = 1u << 4;

std::array<double, 3> triple(const json& v) { return {v.at(0).get<double>(), v.at(1).get<double>(), v.at(2).get<double>()}; }

}  // namespace

MemoryNeed ProjectionSolver::memory_need(const json& parameters, const DomainBox& domain) {
  // About 40 doubles a cell: the face fields and the cell fields of the constructor, the
  // pressure solver's work arrays.
  constexpr double kBytesPerCell = 8 * 40;
  const double cell_size_m = parameters.at("cell_size_m");
  double cells = 1;  // in floating point: a bad case's count may pass 2^64
  for (int a = 0; a < 3; ++a) cells *= std::max(1.0, std::round((domain.max_m[a] - domain.min_m[a]) / cell_size_m));
  return {cells, kBytesPerCell, "/cell_size_m"};
}

ProjectionSolver::ProjectionSolver(const ModelContext& context, const json& p) : context_(context) {
  ambient_pressure_Pa_ = p.at("pressure_Pa");
  density_kg_per_m3_ = ambient_pressure_Pa_ / (p.at("specific_gas_constant_J_per_kg_K").get<double>() *
                                               p.at("temperature_K").get<double>());
  viscosity_Pa_s_ = p.at("viscosity_Pa_s");
  kinematic_viscosity_m2_per_s_ = viscosity_Pa_s_ / density_kg_per_m3_;
  courant_number_ = p.at("courant_number");
  viscous_number_ = p.at("viscous_number");
  implicit_viscosity_ = p.at("viscous_diffusion").get<std::string>() == "implicit";
  compressible_ = p.at("compressible");
  grain_displacement_ = p.at("grain_displacement");
  max_time_step_s_ = p.at("max_time_step_s");
  pressure_tolerance_ = p.at("pressure_tolerance");
  max_pressure_iterations_ = p.at("max_pressure_iterations").get<int>();
  distributed_pressure_ = p.at("pressure_solver") == "hypre";
  if (distributed_pressure_ && !hypre_available())
    throw ParameterError("/pressure_solver", "expected \"multigrid\" in this build, which has no hypre (it needs "
                                             "GRAINFLOW_MPI and libhypre-dev), found \"hypre\"");
  if (distributed_pressure_ && context.mpi_communicator < 0)
    throw ParameterError("/pressure_solver", "expected \"multigrid\" in a run not started by mpirun or srun (hypre "
                                             "needs MPI running; one rank: mpirun -np 1), found \"hypre\"");

  cell_size_m_ = p.at("cell_size_m");
  for (int a = 0; a < 3; ++a) {
    const double lo = context.geometry->domain_min_m[a], hi = context.geometry->domain_max_m[a];
    const double cells = (hi - lo) / cell_size_m_;
    const long n = std::lround(cells);
    if (!(hi > lo) || n < 1 || std::abs(cells - double(n)) > kGridTolerance * cells)
      throw ParameterError("/cell_size_m",
                           fmt::format("expected a cell size that divides the domain into a whole number of cells "
                                       "along every axis, found {} cells of {} m along {} (domain {} to {} m)",
                                       cells, cell_size_m_, kAxisNames[a], lo, hi));
    grid_.cells[a] = int(n);
    grid_.spacing_m[a] = cell_size_m_;
    origin_m_[a] = lo;
  }
  read_treatments(p);
  const double viscous_bound_s = viscous_number_ * cell_size_m_ * cell_size_m_ / kinematic_viscosity_m2_per_s_;
  if (!implicit_viscosity_ && viscous_bound_s < kSmallViscousBound_s)
    context.log_warning(fmt::format("air (projection): mu / rho = {:.3g} m^2/s bounds the explicit viscous step to "
                                    "{:.3g} s on {} m cells; \"viscous_diffusion\": \"implicit\" lifts that bound",
                                    kinematic_viscosity_m2_per_s_, viscous_bound_s, cell_size_m_));
  build_offset_tables();
  classify_faces();

  for (FaceField* field : {&m_, &void_fraction_, &relaxation_, &drag_source_, &conductance_, &velocity_,
                           &face_beta_, &face_grain_velocity_, &m1_, &rate0_, &rate1_, &star_, &density_ratio_,
                           &pressure_conductance_, &increment_})
    for (int c = 0; c < 3; ++c) (*field)[c].assign(lattices_[c].size(), 0.0);
  pressure_Pa_.assign(cells_.size(), 0.0);
  rhs_.assign(cells_.size(), 0.0);
  storage_.assign(compressible_ ? cells_.size() : 0, 0.0);
  stored_mass_.assign(cells_.size(), 0.0);
  cell_solid_fraction_.assign(cells_.size(), 0.0);
  no_displacement_rate_per_s_.assign(grain_displacement_ ? 0 : cells_.size(), 0.0);
  for (int c = 0; c < 3; ++c) {
    cell_velocity_[c].assign(cells_.size(), 0.0);
    cell_gradient_[c].assign(cells_.size(), 0.0);
    grain_drag_[c].assign(cells_.size(), 0.0);
  }

  std::string faces;
  for (int f = 0; f < 6; ++f)
    faces += fmt::format("{}{} {}", f ? ", " : "", kFaceNames[f], kind_name(box_faces_[std::size_t(f)]));
  context.log_info(fmt::format("air (projection): {} x {} x {} cells of {} m, {} gas, rho {:.4g} kg/m3, mu {:.4g} "
                               "Pa s, {} viscous diffusion; {}; {} faces blocked by patches inside the domain; "
                               "pressure by {}",
                               grid_.cells[0], grid_.cells[1], grid_.cells[2], cell_size_m_,
                               compressible_ ? "compressible (isothermal)" : "incompressible", density_kg_per_m3_,
                               viscosity_Pa_s_, implicit_viscosity_ ? "implicit" : "explicit", faces,
                               interior_blocked_faces(), pressure_solver_->describe()));
}

void ProjectionSolver::build_offset_tables() {
  for (int L = 0; L < 3; ++L)
    for (int a = 0; a < 3; ++a) {
      const int n = lattices_[L].n[a];
      auto& table = offsets_[std::size_t(L)][std::size_t(a)];
      table.assign(std::size_t(7 * n), 0);
      for (int s = -3; s <= 3; ++s)
        for (int x = 0; x < n; ++x) {
          const int y = shifted(x, s, n, grid_.periodic[a]);
          if (y >= 0) table[std::size_t((s + 3) * n + x)] = (y - x) * lattices_[L].stride(a);
        }
    }
  for (int a = 0; a < 3; ++a) {
    const int n = grid_.cells[a];
    cell_below_[a].assign(std::size_t(n), 0);
    for (int x = 0; x < n; ++x) {
      const int y = shifted(x, -1, n, grid_.periodic[a]);
      if (y >= 0) cell_below_[a][std::size_t(x)] = (y - x) * cells_.stride(a);
    }
  }
}

const char* ProjectionSolver::kind_name(FaceKind kind) {
  switch (kind) {
    case FaceKind::fluid: return "periodic";
    case FaceKind::wall: return "no_slip";
    case FaceKind::free: return "slip";
    case FaceKind::open: return "open";
  }
  return "unknown";
}

void ProjectionSolver::read_treatments(const json& p) {
  const Geometry& geometry = *context_.geometry;
  const json& chosen = p.at("patches");
  for (const auto& [name, _] : chosen.items())
    if (geometry.find(name) < 0)
      throw ParameterError("/patches/" + name, fmt::format("expected the name of a patch of the geometry ({}), "
                                                           "found \"{}\"",
                                                           geometry.names(), name));
  for (int a = 0; a < 3; ++a) grid_.periodic[std::size_t(a)] = geometry.periodic[std::size_t(a)];
  patch_kind_.assign(geometry.patches.size(), FaceKind::fluid);
  for (std::size_t k = 0; k < geometry.patches.size(); ++k) {
    const Patch& patch = geometry.patches[k];
    FaceKind kind = patch.type == PatchType::wall       ? FaceKind::wall
                    : patch.type == PatchType::symmetry ? FaceKind::free
                    : patch.type == PatchType::open     ? FaceKind::open
                                                        : FaceKind::fluid;  // a periodic face is air on both sides
    const std::string path = "/patches/" + patch.name;
    const json treatment = chosen.contains(patch.name) ? chosen[patch.name] : json::object();
    if (treatment.contains("treatment")) {
      const std::string t = treatment["treatment"];
      if (patch.type == PatchType::periodic)
        throw ParameterError(path + "/treatment", fmt::format("expected no treatment for a periodic face (the "
                                                              "geometry joins it to its opposite face), found \"{}\"",
                                                              t));
      kind = t == "no_slip" ? FaceKind::wall : t == "slip" ? FaceKind::free : FaceKind::open;
    }
    if (patch.face < 0 && kind == FaceKind::open && patch.type != PatchType::open)
      throw ParameterError(path + "/treatment", "expected no_slip or slip for a patch inside the domain (open is for "
                                                "the domain's faces), found \"open\"");
    if (patch.face < 0 && patch.type == PatchType::open) kind = FaceKind::fluid;  // a measuring plane
    patch_kind_[k] = kind;
    if (patch.face < 0) continue;
    box_faces_[std::size_t(patch.face)] = kind;
    const auto v = treatment.contains("wall_velocity_m_per_s") ? triple(treatment["wall_velocity_m_per_s"])
                                                               : std::array<double, 3>{0, 0, 0};
    const bool moving = v[0] != 0 || v[1] != 0 || v[2] != 0;
    if (moving && kind != FaceKind::wall)
      throw ParameterError(path + "/wall_velocity_m_per_s",
                           fmt::format("expected [0, 0, 0] on a face that is not no_slip, found [{}, {}, {}] on a {} "
                                       "face",
                                       v[0], v[1], v[2], kind_name(kind)));
    if (v[std::size_t(patch.axis)] != 0)
      throw ParameterError(path + "/wall_velocity_m_per_s",
                           fmt::format("expected a velocity along the wall ({} component 0), found {} m/s",
                                       kAxisNames[patch.axis], v[std::size_t(patch.axis)]));
    wall_velocity_m_per_s_[std::size_t(patch.face)] = v;
    max_wall_speed_m_per_s_ = std::max(max_wall_speed_m_per_s_, std::hypot(v[0], v[1], v[2]));
  }
  for (const auto& [name, t] : chosen.items())
    if (t.contains("wall_velocity_m_per_s") && geometry.patches[std::size_t(geometry.find(name))].face < 0)
      throw ParameterError("/patches/" + name + "/wall_velocity_m_per_s",
                           "expected a moving wall only on a face of the domain, found it on a patch inside");
  cells_ = grid_.cell_lattice();
  for (int c = 0; c < 3; ++c) lattices_[c] = grid_.face_lattice(c);
}

void ProjectionSolver::classify_faces() {
  const Geometry& geometry = *context_.geometry;
  for (int c = 0; c < 3; ++c) {
    kind_[c].assign(lattices_[c].size(), FaceKind::fluid);
    if (grid_.periodic[c]) continue;
    for (std::size_t f = 0; f < lattices_[c].size(); ++f) {
      const int plane = lattices_[c].point(f)[c];
      if (plane == 0) kind_[c][f] = box_faces_[std::size_t(2 * c)];
      if (plane == grid_.cells[c]) kind_[c][f] = box_faces_[std::size_t(2 * c + 1)];
    }
  }
  for (std::size_t k = 6; k < geometry.patches.size(); ++k)
    if (geometry.active(k) && patch_kind_[k] != FaceKind::fluid && block_faces(geometry.patches[k], patch_kind_[k]) == 0)
      throw ParameterError("/cell_size_m", fmt::format("expected cells fine enough that the patch \"{}\" separates the "
                                                       "centres of at least two of them, found none on {} m cells",
                                                       geometry.patches[k].name, cell_size_m_));
  build_stencil_codes();
  std::array<std::vector<std::uint8_t>, 3> conducting;
  for (int c = 0; c < 3; ++c) {
    conducting[c].resize(lattices_[c].size());
    for (std::size_t f = 0; f < lattices_[c].size(); ++f)
      conducting[c][f] = kind_[c][f] == FaceKind::fluid || kind_[c][f] == FaceKind::open;
  }
  if (distributed_pressure_)
    pressure_solver_ = std::make_unique<HyprePressureSolver>(grid_, conducting, context_.mpi_communicator);
  else
    pressure_solver_ = std::make_unique<MultigridPressureSolver>(grid_, conducting);
}

std::size_t ProjectionSolver::block_faces(const Patch& patch, FaceKind kind) {
  // A face inside the domain is blocked where the patch separates the centres of the two
  // cells it joins (the centre on the patch's plane counted on its positive side): for a
  // patch on a plane of the grid, the faces whose centres lie on it.
  std::size_t blocked = 0;
  for (int c = 0; c < 3; ++c) {
    const Lattice& faces = lattices_[c];
    for (std::size_t f = 0; f < faces.size(); ++f) {
      const auto x = faces.point(f);
      if (!grid_.periodic[c] && (x[c] == 0 || x[c] == grid_.cells[c])) continue;
      Eigen::Vector3d below, above;
      for (int a = 0; a < 3; ++a) {
        below[a] = above[a] = origin_m_[a] + (x[a] + 0.5) * cell_size_m_;
        if (a == c) {
          below[a] = origin_m_[a] + (x[a] - 0.5) * cell_size_m_;
          above[a] = origin_m_[a] + (x[a] + 0.5) * cell_size_m_;
        }
      }
      const double db = patch.signed_distance_m(below), da = patch.signed_distance_m(above);
      if ((db >= 0) == (da >= 0)) continue;
      const double t = db / (db - da);
      if (!patch.covers(below + t * (above - below))) continue;
      kind_[c][f] = kind;
      ++blocked;
    }
  }
  return blocked;
}

std::size_t ProjectionSolver::interior_blocked_faces() const {
  std::size_t blocked = 0;
  for (int c = 0; c < 3; ++c)
    for (std::size_t f = 0; f < lattices_[c].size(); ++f) {
      const auto x = lattices_[c].point(f);
      const bool boundary = !grid_.periodic[c] && (x[c] == 0 || x[c] == grid_.cells[c]);
      if (!boundary && kind_[c][f] != FaceKind::fluid) ++blocked;
    }
  return blocked;
}

void ProjectionSolver::geometry_changed() { classify_faces(); }

bool ProjectionSolver::fluid(int axis, const std::array<int, 3>& x) const {
  return kind_[axis][lattices_[axis].index(x)] == FaceKind::fluid;
}

ProjectionSolver::Neighbour ProjectionSolver::crossing(int c, const std::array<int, 3>& x, int d, int side) const {
  if (d == c)
    return shifted(x[c], side ? 1 : -1, lattices_[c].n[c], grid_.periodic[c]) < 0 ? Neighbour::mirror
                                                                                   : Neighbour::regular;
  // From a face normal to c to its neighbour along d: the plane normal to d between them,
  // at the faces of the cells on either side of the face along c.
  const Lattice& Ld = lattices_[d];
  const int plane = side == 0 ? x[d] : shifted(x[d], 1, Ld.n[d], grid_.periodic[d]);
  Neighbour result = Neighbour::regular;
  for (int t = -1; t <= 0; ++t) {
    const int cell = shifted(x[c], t, grid_.cells[c], grid_.periodic[c]);
    if (cell < 0) continue;
    auto y = x;
    y[c] = cell;
    y[d] = plane;
    const FaceKind k = kind_[d][Ld.index(y)];
    if (k == FaceKind::wall) return Neighbour::no_slip;
    if (k != FaceKind::fluid) result = Neighbour::mirror;
  }
  return result;
}

bool ProjectionSolver::fourth_order_fits(int c, const std::array<int, 3>& x, int d) const {
  if (!fluid(c, x)) return false;
  const Lattice& Lc = lattices_[c];
  const auto& per = grid_.periodic;
  if (d == c) {
    // Faces f-3 .. f+3 along c, nothing but air on f-2 .. f+2.
    for (int s = -3; s <= 3; ++s) {
      auto y = x;
      y[c] = shifted(x[c], s, Lc.n[c], per[c]);
      if (y[c] < 0 || (std::abs(s) <= 2 && !fluid(c, y))) return false;
    }
    return true;
  }
  // The transported velocity on faces g-3 .. g+3 along d, with air on the faces f-1 .. f+1
  // along c beside them; the transporting flux on the planes g-2 .. g+3 across d, for the
  // cells f-2 .. f+1 along c.
  for (int s = -3; s <= 3; ++s)
    for (int t = -1; t <= 1; ++t) {
      auto y = x;
      y[d] = shifted(x[d], s, grid_.cells[d], per[d]);
      y[c] = shifted(x[c], t, Lc.n[c], per[c]);
      if (y[d] < 0 || y[c] < 0 || !fluid(c, y)) return false;
    }
  for (int q = -2; q <= 3; ++q)
    for (int t = -2; t <= 1; ++t) {
      auto y = x;
      y[d] = shifted(x[d], q, lattices_[d].n[d], per[d]);
      y[c] = shifted(x[c], t, grid_.cells[c], per[c]);
      if (y[d] < 0 || y[c] < 0 || !fluid(d, y)) return false;
    }
  return true;
}

void ProjectionSolver::build_stencil_codes() {
  for (int c = 0; c < 3; ++c)
    for (int d = 0; d < 3; ++d) {
      auto& code = code_[std::size_t(c)][std::size_t(d)];
      code.assign(lattices_[c].size(), 0);
      for (std::size_t f = 0; f < code.size(); ++f) {
        if (kind_[c][f] != FaceKind::fluid && kind_[c][f] != FaceKind::open) continue;
        const auto x = lattices_[c].point(f);
        code[f] = std::uint8_t(unsigned(crossing(c, x, d, 0)) | unsigned(crossing(c, x, d, 1)) << 2 |
                               (fourth_order_fits(c, x, d) ? kFourthOrder : 0u));
      }
    }
}

void ProjectionSolver::set_coupling(double dt, const AirCoupling& g) {
  const std::size_t n = cells_.size();
  const auto check = [&](std::size_t size, const char* what) {
    if (size != n)
      throw std::invalid_argument(fmt::format("air (projection): {} has {} values, the grid {} cells", what, size, n));
  };
  check(g.void_fraction.size(), "the void fraction");
  check(g.void_fraction_rate_per_s.size(), "the rate of the void fraction");
  check(g.exchange_coefficient_kg_per_m3_s.size(), "the exchange coefficient");
  for (int c = 0; c < 3; ++c) check(g.grain_velocity_m_per_s[c].size(), "the grain velocity");
  for (std::size_t i = 0; i < n; ++i)
    if (!(g.void_fraction[i] > 0 && g.void_fraction[i] <= 1) || !(g.exchange_coefficient_kg_per_m3_s[i] >= 0))
      throw std::invalid_argument(fmt::format("air (projection): cell {} has void fraction {} and exchange coefficient "
                                              "{} kg/(m3 s); expected a void fraction in (0, 1] and a coefficient >= 0",
                                              i, g.void_fraction[i], g.exchange_coefficient_kg_per_m3_s[i]));
  const double rho = density_kg_per_m3_;
  step_s_ = dt;
  for (std::size_t i = 0; i < n; ++i) cell_solid_fraction_[i] = 1.0 - g.void_fraction[i];
  // The compressible gas: per cell, Phi_new p / (P0 dt) - div((P_f / P0) K grad p) on the
  // left of the pressure equation, the mass at the step's start Phi_old p_old / (P0 dt) on
  // the right (both over the ambient density, as the incompressible equation is written).
  const double P0 = ambient_pressure_Pa_;
  for (std::size_t i = 0; i < n; ++i) {
    const double old_phi = g.void_fraction[i] - dt * g.void_fraction_rate_per_s[i];
    stored_mass_[i] = compressible_ ? old_phi * pressure_Pa_[i] / (P0 * dt) : 0.0;
    if (compressible_) storage_[i] = g.void_fraction[i] / (P0 * dt);
  }
  for (int c = 0; c < 3; ++c) {
    const Lattice& L = lattices_[c];
    for_each_point(L, kParallelPoints, [&](const std::array<int, 3>& x) {
      const std::size_t f = L.index(x);
      // Cell-centre values interpolated to the face: the mean of the cells on either side.
      double phi = 0, beta = 0, up = 0, pressure = 0, count = 0;
      for (int t = -1; t <= 0; ++t) {
        auto y = x;
        y[c] = shifted(x[c], t, grid_.cells[c], grid_.periodic[c]);
        if (y[c] < 0) continue;
        const std::size_t cell = cells_.index(y);
        phi += g.void_fraction[cell];
        beta += g.exchange_coefficient_kg_per_m3_s[cell];
        up += g.grain_velocity_m_per_s[c][cell];
        pressure += pressure_Pa_[cell];
        count += 1;
      }
      phi /= count;
      beta /= count;
      up /= count;
      // The gas density at the step's start over the ambient's; 1 on a face of the box (an
      // open face holds p = 0).
      density_ratio_[c][f] = compressible_ && count == 2 ? 1 + pressure / (count * P0) : 1.0;
      const bool active = kind_[c][f] == FaceKind::fluid || kind_[c][f] == FaceKind::open;
      const double denominator = rho * phi + beta * dt;
      face_beta_[c][f] = active ? beta : 0.0;
      face_grain_velocity_[c][f] = up;
      void_fraction_[c][f] = phi;
      relaxation_[c][f] = rho * phi / denominator;
      drag_source_[c][f] = active ? beta * dt * phi * up / denominator : 0.0;
      conductance_[c][f] = active ? dt * phi * phi / denominator : 0.0;
      pressure_conductance_[c][f] = density_ratio_[c][f] * conductance_[c][f];
    });
  }
  pressure_solver_->set_coefficients(pressure_conductance_, storage_);
}

double ProjectionSolver::wall_velocity(int c, const std::array<int, 3>& x, int d, int side) const {
  if (d == c || grid_.periodic[d]) return 0;
  if (side == 0 && x[d] == 0) return wall_velocity_m_per_s_[std::size_t(2 * d)][std::size_t(c)];
  if (side == 1 && x[d] == grid_.cells[d] - 1) return wall_velocity_m_per_s_[std::size_t(2 * d + 1)][std::size_t(c)];
  return 0;  // a plate
}

double ProjectionSolver::convection(int c, std::size_t face, const std::array<int, 3>& x, const FaceField& m) const {
  // div(m u) for component c at a face normal to c, summed over the directions d:
  // d(m_d u_c)/dx_d in the flux form of Morinishi et al. 1998, m_d transporting u_c.
  const double* u = velocity_[c].data();
  const std::ptrdiff_t F = std::ptrdiff_t(face);
  const double u0 = u[F], m0 = m[c][face];
  // An open face lies on the box: along c it has a cell on one side only.
  const bool on_box = kind_[c][face] == FaceKind::open;
  double sum = 0;
  for (int d = 0; d < 3; ++d) {
    const std::uint8_t code = code_[std::size_t(c)][std::size_t(d)][face];
    const double* md = m[d].data();
    const auto U = [&](int s) { return u[F + offset(c, d, s, x[d])]; };
    // Div.-S4 from the transporting flux at -3/2, -1/2, +1/2, +3/2 from the face along d:
    // 9/8 delta_1(flux u_c) / h - 1/8 delta_3(flux u_c) / (3 h), the flux interpolated to
    // fourth order, (-1, 9, 9, -1) / 16, and u_c to the flux's point by the mean.
    const auto fourth_order = [&](const double* flux) {  // times h
      const double near = flux[2] * (u0 + U(1)) - flux[1] * (U(-1) + u0);
      const double far = flux[3] * (u0 + U(3)) - flux[0] * (U(-3) + u0);
      return (9.0 / 16.0) * near - (1.0 / 48.0) * far;
    };
    const Neighbour below = Neighbour(code & 3u), above = Neighbour((code >> 2) & 3u);
    if (d == c) {
      const auto M = [&](int s) { return md[F + offset(c, c, s, x[c])]; };
      if (code & kFourthOrder) {
        double flux[4];
        for (int q = -2; q <= 1; ++q)  // at the centre of cell q, between faces q and q + 1
          flux[q + 2] = (-M(q - 1) + 9 * M(q) + 9 * M(q + 1) - M(q + 2)) / 16;
        sum += fourth_order(flux);
      } else {
        // Div.-S2: products of the means at the two cell centres; past an open face the
        // product is continued with zero gradient.
        const double plus = above == Neighbour::regular ? 0.25 * (m0 + M(1)) * (u0 + U(1)) : m0 * u0;
        const double minus = below == Neighbour::regular ? 0.25 * (M(-1) + m0) * (U(-1) + u0) : m0 * u0;
        sum += plus - minus;
      }
      continue;
    }
    // The face normal to d at the cell beside this face along c (the cell above it, or the
    // one inside the box for an open face), on the plane below this face along d.
    auto y = x;
    if (on_box && x[c] > 0) y[c] = grid_.cells[c] - 1;
    const std::ptrdiff_t base = std::ptrdiff_t(lattices_[d].index(y));
    if (code & kFourthOrder) {
      double flux[4];
      for (int q = -1; q <= 2; ++q) {  // on the plane q across d, from the cells f-2 .. f+1 along c
        const std::ptrdiff_t row = base + offset(d, d, q, x[d]);
        const auto M = [&](int t) { return md[row + offset(d, c, t, x[c])]; };
        flux[q + 1] = (-M(-2) + 9 * M(-1) + 9 * M(0) - M(1)) / 16;
      }
      sum += fourth_order(flux);
      continue;
    }
    // Div.-S2: the flux on the planes below and above, the mean over the cells beside the
    // face (the one cell of an open face); u_c past walls, plates, free and open faces
    // from its ghost value.
    double flux[2];
    for (int side = 0; side < 2; ++side) {
      const std::ptrdiff_t row = base + (side ? offset(d, d, 1, x[d]) : 0);
      flux[side] = on_box ? md[row] : 0.5 * (md[row + offset(d, c, -1, x[c])] + md[row]);
    }
    const auto ghost = [&](Neighbour kind, int side) {
      return kind == Neighbour::regular   ? U(side ? 1 : -1)
             : kind == Neighbour::no_slip ? 2 * wall_velocity(c, x, d, side) - u0
                                          : u0;
    };
    sum += 0.5 * (flux[1] * (u0 + ghost(above, 1)) - flux[0] * (ghost(below, 0) + u0));
  }
  return sum / cell_size_m_;
}

double ProjectionSolver::diffusion(int c, std::size_t face, const std::array<int, 3>& x, const FaceField& m) const {
  // lap(m_c), second order; ghost values past walls, free and open faces.
  const double* mc = m[c].data();
  const std::ptrdiff_t F = std::ptrdiff_t(face);
  const double m0 = mc[F], phi0 = void_fraction_[c][face];
  double sum = 0;
  for (int d = 0; d < 3; ++d) {
    const std::uint8_t code = code_[std::size_t(c)][std::size_t(d)][face];
    for (int side = 0; side < 2; ++side) {
      const auto kind = Neighbour((code >> (2 * side)) & 3u);
      sum += kind == Neighbour::regular   ? mc[F + offset(c, d, side ? 1 : -1, x[d])]
             : kind == Neighbour::no_slip ? 2 * phi0 * wall_velocity(c, x, d, side) - m0
                                          : m0;
    }
    sum -= 2 * m0;
  }
  return sum / (cell_size_m_ * cell_size_m_);
}

void ProjectionSolver::tendency(const FaceField& m, FaceField& out) {
  for (int c = 0; c < 3; ++c) {
    const std::ptrdiff_t n = std::ptrdiff_t(lattices_[c].size());
#pragma omp parallel for schedule(static) if (lattices_[c].size() >= kParallelPoints)
    for (std::ptrdiff_t f = 0; f < n; ++f) velocity_[c][std::size_t(f)] = m[c][std::size_t(f)] / void_fraction_[c][std::size_t(f)];
  }
  const double nu = kinematic_viscosity_m2_per_s_;
  for (int c = 0; c < 3; ++c) {
    const Lattice& L = lattices_[c];
    for_each_point(L, kParallelPoints, [&](const std::array<int, 3>& x) {
      const std::size_t f = L.index(x);
      const FaceKind kind = kind_[c][f];
      if (kind != FaceKind::fluid && kind != FaceKind::open) {
        out[c][f] = 0;
        return;
      }
      out[c][f] = -convection(c, f, x, m) + nu * diffusion(c, f, x, m);
    });
  }
}

double ProjectionSolver::face_pressure_gradient(int c, const std::array<int, 3>& x) const {
  // Past an open face the ghost cell holds -p, so that p = 0 on the face.
  if (!grid_.periodic[c] && (x[c] == 0 || x[c] == grid_.cells[c])) {
    auto inside = x;
    inside[c] = x[c] == 0 ? 0 : grid_.cells[c] - 1;
    return (x[c] == 0 ? 2 : -2) * pressure_Pa_[cells_.index(inside)] / cell_size_m_;
  }
  const std::size_t above = cells_.index(x);
  return (pressure_Pa_[above] - pressure_Pa_[std::size_t(std::ptrdiff_t(above) + cell_below_[c][std::size_t(x[c])])]) / cell_size_m_;
}

void ProjectionSolver::project(const FaceField& base, const FaceField& m_star, std::span<const double> rate_per_s,
                               FaceField& m) {
  // m = a m* + b u_p - K grad p with the gas's mass conserved: div m = -dPhi/dt, or for the
  // compressible gas (Phi_new P - Phi_old P_old) / dt + div((P_f / P0) m) = 0.
  for (int c = 0; c < 3; ++c) {
    const std::ptrdiff_t n = std::ptrdiff_t(lattices_[c].size());
#pragma omp parallel for schedule(static) if (lattices_[c].size() >= kParallelPoints)
    for (std::ptrdiff_t f = 0; f < n; ++f) {
      const std::size_t i = std::size_t(f);
      m[c][i] = conductance_[c][i] > 0 ? relaxation_[c][i] * m_star[c][i] + drag_source_[c][i] : 0.0;
    }
  }
  if (implicit_viscosity_) implicit_viscous_correction(base, m);
  const auto mass_flux_divergence = [&](int i, int j, int k) {
    const std::array<int, 3> x{i, j, k};
    double div = 0;
    for (int c = 0; c < 3; ++c) {
      const std::size_t below = lattices_[c].index(x);
      const std::size_t above = std::size_t(std::ptrdiff_t(below) + offset(c, c, 1, x[c]));
      div += density_ratio_[c][above] * m[c][above] - density_ratio_[c][below] * m[c][below];
    }
    return div / cell_size_m_;
  };
  const int nx = grid_.cells[0], ny = grid_.cells[1], nz = grid_.cells[2];
  for_each_point(cells_, kParallelPoints, [&](const std::array<int, 3>& x) {
    const std::size_t cell = cells_.index(x);
    rhs_[cell] = -(mass_flux_divergence(x[0], x[1], x[2]) + rate_per_s[cell]) + stored_mass_[cell];
  });
  removed_divergence_per_s_ = 0;
  for (double r : rhs_) removed_divergence_per_s_ = std::max(removed_divergence_per_s_, std::abs(r));
  const auto result = pressure_solver_->solve(rhs_, pressure_Pa_, pressure_tolerance_, max_pressure_iterations_);
  report_.pressure_iterations += result.iterations;
  report_.pressure_residual = result.relative_residual;
  if (!result.converged)
    context_.log_warning(fmt::format("air (projection): the pressure equation reached a relative residual of {:.3g} "
                                     "after {} iterations, short of the tolerance {:.3g}",
                                     result.relative_residual, result.iterations, pressure_tolerance_));
  for (int c = 0; c < 3; ++c) {
    const Lattice& L = lattices_[c];
    for_each_point(L, kParallelPoints, [&](const std::array<int, 3>& x) {
      const std::size_t f = L.index(x);
      if (conductance_[c][f] > 0) m[c][f] -= conductance_[c][f] * face_pressure_gradient(c, x);
    });
  }
  double worst = 0;
#pragma omp parallel for collapse(2) reduction(max : worst) schedule(static) if (cells_.size() >= kParallelPoints)
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t cell = cells_.index(i, j, k);
        const double stored = compressible_ ? storage_[cell] * pressure_Pa_[cell] - stored_mass_[cell] : 0.0;
        worst = std::max(worst, std::abs(mass_flux_divergence(i, j, k) + rate_per_s[cell] + stored));
      }
  report_.max_divergence_error_per_s = worst;
}

void ProjectionSolver::implicit_viscous_correction(const FaceField& base, FaceField& m) {
  // Backward Euler for the viscous term and the drag in delta form (Beam and Warming 1978;
  // Douglas and Gunn 1964): with D = 1 + beta dt / (rho Phi) = 1 / a per face and
  // s = nu dt / h^2, the explicit increment r = (m - K grad p_last) - base, m on entry being
  // a m* + b u_p, becomes dm = [D - s h^2 lap]^-1 D r, approximated by the factors
  //   (D - s h^2 Lx) D^-1 (D - s h^2 Ly) D^-1 (D - s h^2 Lz) dm = D r,
  // and m = base + dm + K grad p_last. Where r = 0 (a steady state) dm = 0: the steady
  // states are the explicit scheme's; for s -> 0, dm = r and m is unchanged.
  const double s = kinematic_viscosity_m2_per_s_ * step_s_ / (cell_size_m_ * cell_size_m_);
  for (int c = 0; c < 3; ++c) {
    const Lattice& L = lattices_[c];
    for_each_point(L, kParallelPoints, [&](const std::array<int, 3>& x) {
      const std::size_t f = L.index(x);
      increment_[c][f] = conductance_[c][f] > 0
                             ? m[c][f] - conductance_[c][f] * face_pressure_gradient(c, x) - base[c][f]
                             : 0.0;
    });
    for (int d = 0; d < 3; ++d) solve_viscous_lines(c, d, s, increment_[c]);
    for_each_point(L, kParallelPoints, [&](const std::array<int, 3>& x) {
      const std::size_t f = L.index(x);
      if (conductance_[c][f] > 0)
        m[c][f] = base[c][f] + increment_[c][f] + conductance_[c][f] * face_pressure_gradient(c, x);
    });
  }
}

void ProjectionSolver::solve_viscous_lines(int c, int d, double s, std::vector<double>& v) const {
  // v <- (D - s h^2 L_d)^-1 D v on every line of faces normal to c along d, kLines
  // neighbouring lines at a time. The row of a face: D + s (2 + its no-slip sides - its
  // mirror sides) on the diagonal, -s to each regular neighbour that is air (the others hold
  // m = 0); the faces without air, and the lanes of a batch without a line, keep 0.
  const Lattice& L = lattices_[c];
  const int n = L.n[d], e1 = d == 0 ? 1 : 0, e2 = d == 2 ? 1 : 2;
  const std::ptrdiff_t stride = L.stride(d);
  const bool periodic = grid_.periodic[d];
  const int lines = L.n[e1] * L.n[e2];
  const int batches = (lines + int(kLines) - 1) / int(kLines);
  const auto& code = code_[std::size_t(c)][std::size_t(d)];
#pragma omp parallel if (L.size() >= kParallelPoints)
  {
    const std::size_t size = std::size_t(n) * kLines;
    std::vector<double> buffer(7 * size);
    double* lower = buffer.data();
    double* diagonal = lower + size;
    double* upper = diagonal + size;
    double* x = upper + size;
    const TridiagonalWork work{{x + size, size}, {x + 2 * size, size}, {x + 3 * size, size}};
#pragma omp for schedule(static)
    for (int batch = 0; batch < batches; ++batch) {
      std::size_t first[kLines];
      bool used[kLines];
      for (std::size_t b = 0; b < kLines; ++b) {
        const int line = batch * int(kLines) + int(b);
        used[b] = line < lines;
        std::array<int, 3> start{};
        start[std::size_t(e1)] = (used[b] ? line : 0) % L.n[e1];
        start[std::size_t(e2)] = (used[b] ? line : 0) / L.n[e1];
        first[b] = L.index(start);
      }
      const auto face = [&](std::size_t b, int i) { return std::size_t(std::ptrdiff_t(first[b]) + i * stride); };
      for (int i = 0; i < n; ++i)
        for (std::size_t b = 0; b < kLines; ++b) {
          const std::size_t at = std::size_t(i) * kLines + b, f = face(b, i);
          lower[at] = upper[at] = 0;
          if (!used[b] || !(conductance_[c][f] > 0)) {
            diagonal[at] = 1;
            x[at] = 0;
            continue;
          }
          const double D = 1 / relaxation_[c][f];
          double sides = 2;
          for (int side = 0; side < 2; ++side) {
            const auto kind = Neighbour((code[f] >> (2 * side)) & 3u);
            if (kind == Neighbour::no_slip) sides += 1;
            if (kind == Neighbour::mirror) sides -= 1;
            if (kind != Neighbour::regular) continue;
            const int j = shifted(i, side ? 1 : -1, n, periodic);
            if (conductance_[c][face(b, j)] > 0) (side ? upper : lower)[at] = -s;
          }
          diagonal[at] = D + s * sides;
          x[at] = D * v[f];
        }
      if (periodic)
        solve_cyclic_tridiagonal(std::size_t(n), lower, diagonal, upper, x, work);
      else
        solve_tridiagonal(std::size_t(n), lower, diagonal, upper, x, work.factor.data());
      for (int i = 0; i < n; ++i)
        for (std::size_t b = 0; b < kLines; ++b)
          if (used[b]) v[face(b, i)] = x[std::size_t(i) * kLines + b];
    }
  }
}

void ProjectionSolver::advance(double dt, const AirCoupling& deposited) {
  if (!(dt > 0)) throw std::invalid_argument(fmt::format("air (projection): expected a step > 0 s, found {} s", dt));
  AirCoupling grains = deposited;
  if (!grain_displacement_) grains.void_fraction_rate_per_s = no_displacement_rate_per_s_;
  set_coupling(dt, grains);
  report_ = AirStepReport{};
  // Heun: m1 = P(m + dt R(m)), m_next = P(m + dt/2 (R(m) + R(m1))), P the implicit drag
  // and projection of one step dt.
  m0_ = m_;  // the step's start, the base of both stages' implicit viscous step
  tendency(m0_, rate0_);
  for (int c = 0; c < 3; ++c)
    for (std::size_t f = 0; f < m_[c].size(); ++f) star_[c][f] = m0_[c][f] + dt * rate0_[c][f];
  project(m0_, star_, grains.void_fraction_rate_per_s, m1_);
  tendency(m1_, rate1_);
  for (int c = 0; c < 3; ++c)
    for (std::size_t f = 0; f < m_[c].size(); ++f) star_[c][f] = m0_[c][f] + 0.5 * dt * (rate0_[c][f] + rate1_[c][f]);
  project(m0_, star_, grains.void_fraction_rate_per_s, m_);
  update_outputs();
  assign_grain_drag();
  check_pressure_range();
}

void ProjectionSolver::check_pressure_range() {
  if (compressible_) {
    // The absolute pressure must stay positive; it cannot while the step resolves the
    // compression, so a negative one is a step far too long for the flow.
    const auto lowest = std::min_element(pressure_Pa_.begin(), pressure_Pa_.end());
    if (lowest != pressure_Pa_.end() && !(ambient_pressure_Pa_ + *lowest > 0)) {
      const auto x = cells_.point(std::size_t(lowest - pressure_Pa_.begin()));
      throw std::runtime_error(fmt::format(
          "air (projection): the absolute pressure fell to {:.3g} Pa at cell ({}, {}, {}) (ambient {:.3g} Pa): the air "
          "step does not resolve the compression; lower max_time_step_s or courant_number",
          ambient_pressure_Pa_ + *lowest, x[0], x[1], x[2], ambient_pressure_Pa_));
    }
    return;
  }
  warn_if_compressible();
}

void ProjectionSolver::warn_if_compressible() {
  // The air is taken incompressible (Eq 19), which holds while the gauge pressure is small
  // against the ambient: at 10 Pa a sealed bin filling with grains breaks it.
  if (warned_compressible_) return;
  double largest = 0;
  for (double p : pressure_Pa_) largest = std::max(largest, std::abs(p));
  if (largest <= kIncompressibleGaugeFraction * ambient_pressure_Pa_) return;
  warned_compressible_ = true;
  context_.log_warning(fmt::format(
      "air (projection): the gauge pressure reached {:.3g} Pa, {:.0f} % of the ambient {:.3g} Pa; the incompressible "
      "model (Eq 19) assumes it stays below {:.0f} %, so the air's pressures and flows are not trustworthy here; "
      "\"compressible\": true takes the air as an isothermal gas",
      largest, 100 * largest / ambient_pressure_Pa_, ambient_pressure_Pa_, 100 * kIncompressibleGaugeFraction));
}

void ProjectionSolver::assign_grain_drag() {
  // The last projection gave each fluid face the drag beta (u_p - u) per unit volume for the
  // whole step; the grains get the opposite. Each face's share goes to its cells in
  // proportion to their solid fractions, so that no cell without grains holds any and the
  // sum over cells is exactly the sum over faces.
  for (int c = 0; c < 3; ++c) {
    const Lattice& L = lattices_[c];
    const auto face_force = [&](std::size_t f) {
      return face_beta_[c][f] > 0 ? face_beta_[c][f] * (m_[c][f] / void_fraction_[c][f] - face_grain_velocity_[c][f]) : 0.0;
    };
    for_each_point(cells_, kParallelPoints, [&](const std::array<int, 3>& x) {
      const std::size_t cell = cells_.index(x);
      const double own = cell_solid_fraction_[cell];
      double force = 0;
      for (int side = 0; side < 2; ++side) {  // the faces below and above the cell along c
        auto face = x;
        face[c] = side == 0 ? x[c] : shifted(x[c], 1, L.n[c], grid_.periodic[c]);
        auto other = x;
        other[c] = shifted(x[c], side == 0 ? -1 : 1, grid_.cells[c], grid_.periodic[c]);
        const bool inside = other[c] >= 0 && other[c] < grid_.cells[c];
        const double neighbour = inside ? cell_solid_fraction_[cells_.index(other)] : 0.0;
        if (own + neighbour > 0) force += face_force(L.index(face)) * own / (own + neighbour);
      }
      grain_drag_[c][cell] = force;
    });
  }
}

std::vector<double> ProjectionSolver::save_state() const {
  std::vector<double> state;
  for (const auto* field : {&m_, &void_fraction_, &face_beta_, &face_grain_velocity_})
    for (const auto& component : *field) state.insert(state.end(), component.begin(), component.end());
  state.insert(state.end(), pressure_Pa_.begin(), pressure_Pa_.end());
  state.insert(state.end(), cell_solid_fraction_.begin(), cell_solid_fraction_.end());
  return state;
}

void ProjectionSolver::restore_state(std::span<const double> state) {
  std::size_t at = 0;
  const auto take = [&](std::vector<double>& v) {
    if (at + v.size() > state.size())
      throw std::invalid_argument("air (projection): the saved state is shorter than this grid needs");
    std::copy(state.begin() + std::ptrdiff_t(at), state.begin() + std::ptrdiff_t(at + v.size()), v.begin());
    at += v.size();
  };
  for (auto* field : {&m_, &void_fraction_, &face_beta_, &face_grain_velocity_})
    for (auto& component : *field) take(component);
  take(pressure_Pa_);
  take(cell_solid_fraction_);
  if (at != state.size()) throw std::invalid_argument("air (projection): the saved state does not fit this grid");
  update_outputs();
  assign_grain_drag();
}

void ProjectionSolver::update_outputs() {
  double fastest = 0;
  for (int c = 0; c < 3; ++c)
    for (std::size_t f = 0; f < m_[c].size(); ++f)
      if (conductance_[c][f] > 0) fastest = std::max(fastest, std::abs(m_[c][f] / void_fraction_[c][f]));
  max_speed_m_per_s_ = fastest;
  for (int c = 0; c < 3; ++c) {
    const Lattice& L = lattices_[c];
    for_each_point(cells_, kParallelPoints, [&](const std::array<int, 3>& lo) {
      auto hi = lo;
      hi[c] = shifted(lo[c], 1, L.n[c], grid_.periodic[c]);
      const std::size_t a = L.index(lo), b = L.index(hi), cell = cells_.index(lo);
      // Velocity: mean of the interstitial velocities on the two faces. Pressure
      // gradient: mean over the faces that conduct (one-sided beside a wall or plate).
      cell_velocity_[c][cell] = 0.5 * (m_[c][a] / void_fraction_[c][a] + m_[c][b] / void_fraction_[c][b]);
      double gradient = 0, count = 0;
      if (conductance_[c][a] > 0) {
        gradient += face_pressure_gradient(c, lo);
        count += 1;
      }
      if (conductance_[c][b] > 0) {
        gradient += face_pressure_gradient(c, hi);
        count += 1;
      }
      cell_gradient_[c][cell] = count > 0 ? gradient / count : 0.0;
    });
  }
}

AirGrid ProjectionSolver::grid() const { return AirGrid{grid_.cells, cell_size_m_, origin_m_, grid_.periodic}; }

double ProjectionSolver::max_time_step_s() const {
  double dt = max_time_step_s_;
  if (!implicit_viscosity_)
    dt = std::min(dt, viscous_number_ * cell_size_m_ * cell_size_m_ / kinematic_viscosity_m2_per_s_);
  const double speed = std::max(max_speed_m_per_s_, max_wall_speed_m_per_s_);
  if (speed > 0) dt = std::min(dt, courant_number_ * cell_size_m_ / speed);
  return dt;
}

std::array<std::span<const double>, 3> ProjectionSolver::velocity_m_per_s() const {
  return {cell_velocity_[0], cell_velocity_[1], cell_velocity_[2]};
}

std::array<std::span<const double>, 3> ProjectionSolver::pressure_gradient_Pa_per_m() const {
  return {cell_gradient_[0], cell_gradient_[1], cell_gradient_[2]};
}

double ProjectionSolver::open_boundary_outflow_m3_per_s() const {
  double outflow = 0;
  for (int c = 0; c < 3; ++c)
    for (std::size_t f = 0; f < m_[c].size(); ++f) {
      if (kind_[c][f] != FaceKind::open) continue;
      outflow += (lattices_[c].point(f)[c] == 0 ? -1.0 : 1.0) * m_[c][f] * cell_size_m_ * cell_size_m_;
    }
  return outflow;
}

}  // namespace grainflow::projection
