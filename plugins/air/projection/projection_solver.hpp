#pragma once
// The air solver of plugin "projection": the volume-averaged air of the paper's section
// 2.2 (Eq 18, 19; model-notes section 3) with Phi the void fraction,
//
//   d(Phi)/dt + div(Phi u) = 0                                                  (Eq 19)
//   rho [d(Phi u)/dt + div(Phi u u)] = -Phi grad P + mu lap(Phi u) + beta (u_p - u)   (Eq 18)
//
// on a uniform grid of cubic cells with staggered velocities. The unknown on the faces is
// the superficial velocity m = Phi u, which Eq 18 and 19 are written in.
//
// One step of dt (grains frozen as given):
//  - Convection div(m u) in the flux form of Morinishi et al. (1998, J. Comput. Phys. 143,
//    90-124, scheme "Div.-S4"): fourth-order central differences and fourth-order
//    interpolation of the transporting flux where the stencil (three cells either way along
//    the derivative, two across) meets no wall, plate or open face; the second-order form
//    "Div.-S2" (the classic MAC fluxes) elsewhere. The paper: fourth-order central
//    differences for convection, second order for the other terms.
//  - Diffusion (mu/rho) lap(m), second order; no-slip walls and plates by mirror ghost
//    values (-m, plus twice a wall's velocity), free faces by symmetric ones (+m), open
//    faces by zero normal gradient (+m).
//  - Time: Heun's second-order Runge-Kutta (the explicit trapezoidal rule) for convection
//    and diffusion. Drag and pressure are implicit (backward Euler) at each of the two
//    stages, so that a stage solves
//        rho (m - m*) / dt = -Phi grad p + beta (u_p - m / Phi),   div m = -dPhi/dt,
//    i.e. m = a m* + b u_p - K grad p with a = rho Phi / (rho Phi + beta dt),
//    b = beta dt Phi / (rho Phi + beta dt), K = dt Phi^2 / (rho Phi + beta dt), and the
//    pressure equation div(K grad p) = div(a m* + b u_p) + dPhi/dt. The drag relaxation
//    (beta dt / (rho Phi) up to about 1e3 in the packed bed) then bounds nothing: the air
//    relaxes to the grain velocity in one step, and the step is bounded by the air's own
//    Courant number and viscous limit.
//  - Option viscous_diffusion "implicit": the viscous term and the drag by backward Euler
//    in delta form about the step's start m_n (Beam and Warming 1978), approximately
//    factorised (Douglas and Gunn 1964) into one tridiagonal solve per axis and component:
//    with D = 1 / a and s = nu dt / h^2, the explicit increment r = a m* + b u_p -
//    K grad p_last - m_n becomes dm with (D - s h^2 Lx) D^-1 (D - s h^2 Ly) D^-1
//    (D - s h^2 Lz) dm = D r, then m = m_n + dm - K grad (p - p_last). Steady states are the
//    explicit scheme's; the viscous bound on the step goes.
//  - Option compressible: an isothermal ideal gas, rho = (P0 + p) / (R T), in place of
//    Eq 19: per cell (Phi_new P - Phi_old P_old) / dt + div((P_f / P0) m) = 0 with P_f the
//    face's pressure at the step's start, which adds Phi_new / (P0 dt) p to the pressure
//    equation's operator. The momentum equation keeps the ambient density.
//  - Option grain_displacement false (an ablation): dPhi/dt is left out of the mass
//    balance, div m = 0; the grains then move through the gas without displacing it.
//  - The pressure equation is solved by multigrid-preconditioned conjugate gradients
//    (multigrid_pressure_solver.hpp; on many ranks hypre's, hypre_pressure_solver.hpp)
//    until no cell keeps a divergence error |div m + dPhi/dt| above
//    pressure_tolerance times the largest divergence the projection removes.
//  - Gravity on the air is left out: rho g, about 12 N/m3 at 1 atm, would only add a
//    hydrostatic pressure gradient whose buoyancy on the grains, (1 - Phi) rho g, is 5e-4
//    of their weight (rho_p = 2500 kg/m3).
//
// Boundaries, from the case's geometry (ModelContext::geometry), per patch name: each face
// of the box no-slip (optionally moving along itself), slip (no normal flow, no tangential
// stress), periodic, or open (p = 0 gauge on the face, zero normal gradient of the
// velocity, air may enter or leave). A patch inside the box, axis-aligned or inclined,
// blocks the cell faces between every two cells whose centres it separates: a staircase,
// watertight, that is exactly the patch for one on a plane of the grid (the hopper
// bottom). A removed patch (an event) joins its faces to the air.

#include "mac_grid.hpp"
#include "hypre_pressure_solver.hpp"
#include "multigrid_pressure_solver.hpp"

#include <grainflow/air.hpp>
#include <grainflow/manifest.hpp>
#include <grainflow/model_context.hpp>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace grainflow::projection {

/// The plugin's parameter schema (every parameter with type, unit, default, range and description).
extern const char* const kParameterSchema;

class ProjectionSolver final : public AirSolver {
 public:
  /// Builds the solver from validated parameters (defaults filled in); throws
  /// ParameterError for parameters that do not fit the domain or each other.
  ProjectionSolver(const ModelContext& context, const nlohmann::json& parameters);
  /// The cells the constructor will allocate over the domain (cell_size_m along every axis,
  /// also across the plane of a 2-D case) and the bytes each takes, for the core's memory
  /// estimate before anything is built (PluginManifest::memory_need).
  static MemoryNeed memory_need(const nlohmann::json& parameters, const DomainBox& domain);

  AirGrid grid() const override;
  double max_time_step_s() const override;
  void advance(double dt_s, const AirCoupling& grains) override;
  /// The pressure iterations of both projections of the last step; the residual and the
  /// divergence error of the second, after which the velocity is reported.
  AirStepReport last_step() const override { return report_; }
  std::array<std::span<const double>, 3> drag_on_grains_N_per_m3() const override {
    return {grain_drag_[0], grain_drag_[1], grain_drag_[2]};
  }
  std::array<std::span<const double>, 3> velocity_m_per_s() const override;
  std::span<const double> pressure_Pa() const override { return pressure_Pa_; }
  std::array<std::span<const double>, 3> pressure_gradient_Pa_per_m() const override;
  double gas_density_kg_per_m3() const override { return density_kg_per_m3_; }
  double gas_viscosity_Pa_s() const override { return viscosity_Pa_s_; }
  double ambient_pressure_Pa() const override { return ambient_pressure_Pa_; }
  std::vector<double> save_state() const override;
  void restore_state(std::span<const double> state) override;
  /// A patch was removed: the faces it blocked join the air, from the next step on.
  void geometry_changed() override;
  /// Whether air flows through the face normal to `axis` at lattice point `x` (an open
  /// face of the box counts; a wall, a plane of symmetry or a blocked face does not).
  bool face_conducts(int axis, const std::array<int, 3>& x) const {
    const FaceKind k = kind_[axis][lattices_[axis].index(x)];
    return k == FaceKind::fluid || k == FaceKind::open;
  }

  /// Net volume flow of air out of the domain through its open faces, sum of m . n over
  /// them times the face area (m^3/s), after the last step.
  double open_boundary_outflow_m3_per_s() const;
  /// max |div(Phi u) + dPhi/dt| before the last projection of the last step: the
  /// divergence it removed, down to pressure_tolerance times this (per second).
  double removed_divergence_per_s() const { return removed_divergence_per_s_; }

 private:
  /// What a cell face is: fluid inside the air, or one of the kinds of boundary.
  enum class FaceKind : std::uint8_t { fluid, wall, free, open };
  /// How a stencil reaches past a face to its neighbour along one direction.
  enum class Neighbour : std::uint8_t { regular, no_slip, mirror };

  using FaceField = std::array<std::vector<double>, 3>;

  static const char* kind_name(FaceKind kind);
  /// Each patch's treatment (from its type or the parameters) and the grid's periodicity.
  void read_treatments(const nlohmann::json& parameters);
  /// The index offsets of the shifts -3..3 along each axis of each face lattice (offsets_),
  /// and of the cell below along each axis (cell_below_); 0 where a shift leaves the grid.
  void build_offset_tables();
  /// The kind of every cell face from the geometry as it is now (removed patches left
  /// out), the stencils and the pressure solver that follow from them.
  void classify_faces();
  /// Marks the faces a patch inside the domain blocks; returns how many.
  std::size_t block_faces(const Patch& patch, FaceKind kind);
  std::size_t interior_blocked_faces() const;
  void build_stencil_codes();
  Neighbour crossing(int c, const std::array<int, 3>& x, int d, int side) const;
  bool fourth_order_fits(int c, const std::array<int, 3>& x, int d) const;
  bool fluid(int axis, const std::array<int, 3>& x) const;

  void set_coupling(double dt_s, const AirCoupling& grains);
  void tendency(const FaceField& m, FaceField& out);
  double convection(int c, std::size_t face, const std::array<int, 3>& x, const FaceField& m) const;
  double diffusion(int c, std::size_t face, const std::array<int, 3>& x, const FaceField& m) const;
  double wall_velocity(int c, const std::array<int, 3>& x, int d, int side) const;
  /// One stage's implicit drag and projection of m* (and with implicit viscosity its viscous
  /// step, in delta form about `base`, the step's start) into m.
  void project(const FaceField& base, const FaceField& m_star, std::span<const double> rate_per_s, FaceField& m);
  void implicit_viscous_correction(const FaceField& base, FaceField& m);
  /// v <- (D - s h^2 L_d)^-1 D v on the lines along d of the faces normal to c.
  void solve_viscous_lines(int c, int d, double s, std::vector<double>& v) const;
  double face_pressure_gradient(int c, const std::array<int, 3>& x) const;
  void update_outputs();
  /// The drag of the last projection on the grains, from the faces to the cells.
  void assign_grain_drag();
  /// Compressible gas: stops on a non-positive absolute pressure. Incompressible: warns once
  /// when the gauge pressure leaves the incompressible range.
  void check_pressure_range();
  void warn_if_compressible();
  /// Largest gauge pressure, as a fraction of the ambient, the incompressible model accepts.
  static constexpr double kIncompressibleGaugeFraction = 0.05;
  /// An explicit viscous bound below this (s) is reported at start-up with its remedy: the
  /// grains' step is a few microseconds, and the air would need several steps per grain step.
  static constexpr double kSmallViscousBound_s = 1e-5;
  bool warned_compressible_ = false;

  std::ptrdiff_t offset(int lattice, int axis, int s, int x) const {
    return offsets_[std::size_t(lattice)][std::size_t(axis)][std::size_t((s + 3) * lattices_[lattice].n[axis] + x)];
  }

  // Gas and numerics.
  double density_kg_per_m3_ = 0, viscosity_Pa_s_ = 0, ambient_pressure_Pa_ = 0, kinematic_viscosity_m2_per_s_ = 0;
  double courant_number_ = 0, viscous_number_ = 0, max_time_step_s_ = 0, pressure_tolerance_ = 0;
  int max_pressure_iterations_ = 0;
  bool implicit_viscosity_ = false, compressible_ = false, grain_displacement_ = true;

  // Grid and boundaries.
  CellGrid grid_;
  std::array<double, 3> origin_m_{};
  double cell_size_m_ = 0;
  Lattice cells_;
  std::array<Lattice, 3> lattices_;  ///< faces normal to x, y, z
  std::array<std::vector<FaceKind>, 3> kind_;
  std::array<FaceKind, 6> box_faces_{};  ///< x_min, x_max, y_min, y_max, z_min, z_max
  std::vector<FaceKind> patch_kind_;     ///< per patch of the geometry; fluid: the air ignores it
  std::array<std::array<double, 3>, 6> wall_velocity_m_per_s_{};
  double max_wall_speed_m_per_s_ = 0;
  /// Per face and direction: bits 0-1 the neighbour below, 2-3 above, 4 fourth-order convection.
  std::array<std::array<std::vector<std::uint8_t>, 3>, 3> code_;
  std::array<std::array<std::vector<std::ptrdiff_t>, 3>, 3> offsets_;  ///< [lattice][axis][(s + 3) n + x]
  std::array<std::vector<std::ptrdiff_t>, 3> cell_below_;  ///< per axis and coordinate: to the cell below (wrapped)
  std::unique_ptr<PressureEquationSolver> pressure_solver_;
  bool distributed_pressure_ = false;  ///< hypre's solver over the ranks, else the multigrid on each

  // State: superficial velocity on the faces, gauge pressure at the cells.
  FaceField m_;
  std::vector<double> pressure_Pa_;

  // The grains of this step, on the faces (and their solid fraction at the cells).
  FaceField void_fraction_, relaxation_, drag_source_, conductance_, velocity_, face_beta_, face_grain_velocity_;
  std::vector<double> cell_solid_fraction_;
  std::vector<double> no_displacement_rate_per_s_;  ///< zeros, the dPhi/dt seen without grain_displacement
  double step_s_ = 0;
  // The compressible gas (all 1 and 0 for the incompressible one): the density at the step's
  // start over the ambient's on the faces, the conductance the pressure equation sees
  // (density ratio times K), and at the cells Phi_new / (P0 dt) and Phi_old p_old / (P0 dt).
  FaceField density_ratio_, pressure_conductance_;
  std::vector<double> storage_, stored_mass_;
  FaceField increment_;  ///< the implicit viscous step's dm
  FaceField m0_, m1_, rate0_, rate1_, star_;  ///< Runge-Kutta stages
  std::vector<double> rhs_;

  // Outputs.
  std::array<std::vector<double>, 3> cell_velocity_, cell_gradient_, grain_drag_;
  double max_speed_m_per_s_ = 0, removed_divergence_per_s_ = 0;
  AirStepReport report_;
  ModelContext context_;
};

}  // namespace grainflow::projection
