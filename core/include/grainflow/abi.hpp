#pragma once
// grainflow plugin SDK: what the core compares with a plugin before it calls any of the
// plugin's code, beyond the ABI version and the build fingerprint (plugin.hpp). A plugin
// needs nothing from this header: GRAINFLOW_PLUGIN exports it as grainflow_plugin_build.
//
// Each table is computed at compile time, by the plugin's compiler from the SDK headers the
// plugin was built against, and by the core's compiler from its own:
//   settings  the macros that change what a type of the standard library, Eigen or
//             nlohmann_json is (compared): a plugin built with -D_GLIBCXX_DEBUG has another
//             std::vector. Not among them: NDEBUG, _GLIBCXX_ASSERTIONS and the optimisation
//             level, which add checks or speed and change no type.
//   layout    size and alignment of every struct and class that crosses the boundary (the
//             SDK's, and the library types they hold), and the offset and size of each data
//             member (compared). A header edited on one side, or an older copy of it, shows here.
//   target    the optimisation (__OPTIMIZE__) and the vector instruction sets (not compared:
//             a run warns of a plugin built without optimisation; a plugin compiled for an
//             instruction set the processor does not execute is refused; the sets are named
//             when an Eigen alignment differs, which they set).
// What no table covers: the virtual functions of the five interfaces (their order, number and
// signatures: for those only sizeof is compared, the size of the vtable pointer), the values of
// enumerators, what members mean, and the layout of the tables themselves. Those change only
// with GRAINFLOW_PLUGIN_ABI_VERSION (version.hpp), which any change to them must bump.

#include <grainflow/air.hpp>
#include <grainflow/boundary.hpp>
#include <grainflow/constitutive.hpp>
#include <grainflow/drag.hpp>
#include <grainflow/geometry.hpp>
#include <grainflow/manifest.hpp>
#include <grainflow/model_context.hpp>
#include <grainflow/observer.hpp>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#define GRAINFLOW_STRINGIFY_(x) #x
#define GRAINFLOW_STRINGIFY(x) GRAINFLOW_STRINGIFY_(x)

namespace grainflow {

/// A macro as the compiler saw it: `text` is its expansion, or its own name where it is not
/// defined (what stringifying an undefined macro gives).
struct BuildSetting {
  const char* name;
  const char* text;
};

/// A struct's size and alignment (member empty), or one data member's size and offset.
struct LayoutEntry {
  const char* type;
  const char* member;
  std::uint32_t size_bytes;
  std::uint32_t alignment_bytes;
  std::uint32_t offset_bytes;  ///< offsetof(type, member); 0 for the struct itself
};

/// The tables of this header as one plugin was built: what grainflow_plugin_build holds.
struct PluginBuild {
  const BuildSetting* settings;
  std::uint32_t setting_count;
  const LayoutEntry* layout;
  std::uint32_t layout_count;
  const BuildSetting* target;
  std::uint32_t target_count;
};

#define GRAINFLOW_SETTING_(macro) ::grainflow::BuildSetting{#macro, GRAINFLOW_STRINGIFY(macro)}

/// The library-ABI macros (compared).
constexpr auto build_settings() {
  return std::array{
      GRAINFLOW_SETTING_(_GLIBCXX_DEBUG),             // libstdc++'s debug containers: another std::vector
      GRAINFLOW_SETTING_(_GLIBCXX_USE_CXX11_ABI),     // libstdc++'s std::string and std::list
      GRAINFLOW_SETTING_(_LIBCPP_ABI_VERSION),        // libc++'s
      GRAINFLOW_SETTING_(EIGEN_MAX_ALIGN_BYTES),      // Eigen's allocations (set by the instruction set)
      GRAINFLOW_SETTING_(EIGEN_MAX_STATIC_ALIGN_BYTES),  // Eigen's fixed-size types (likewise)
      GRAINFLOW_SETTING_(EIGEN_DONT_VECTORIZE),       // sets both alignments to 0
      GRAINFLOW_SETTING_(EIGEN_DEFAULT_TO_ROW_MAJOR),  // Eigen::Matrix3d stored by rows
      GRAINFLOW_SETTING_(JSON_DIAGNOSTICS),           // nlohmann::json with a parent pointer
  };
}

/// The optimisation and the vector instruction sets (not compared).
constexpr auto target_flags() {
  return std::array{
      GRAINFLOW_SETTING_(__OPTIMIZE__), GRAINFLOW_SETTING_(__SSE2__),      GRAINFLOW_SETTING_(__SSE3__),
      GRAINFLOW_SETTING_(__SSSE3__),    GRAINFLOW_SETTING_(__SSE4_1__),    GRAINFLOW_SETTING_(__SSE4_2__),
      GRAINFLOW_SETTING_(__AVX__),      GRAINFLOW_SETTING_(__AVX2__),      GRAINFLOW_SETTING_(__FMA__),
      GRAINFLOW_SETTING_(__AVX512F__),  GRAINFLOW_SETTING_(__AVX512DQ__),  GRAINFLOW_SETTING_(__AVX512BW__),
      GRAINFLOW_SETTING_(__AVX512VL__), GRAINFLOW_SETTING_(__ARM_NEON),    GRAINFLOW_SETTING_(__ARM_FEATURE_SVE),
      GRAINFLOW_SETTING_(__VSX__),
  };
}

#undef GRAINFLOW_SETTING_

// ModelContext and ObserverView hold std::function, which makes them not standard-layout: the
// C++ standard leaves offsetof on them to the compiler, and GCC and Clang give the offsets of
// the Itanium C++ ABI for any class without virtual bases, with a warning this silences.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Winvalid-offsetof"
template <class T>
constexpr LayoutEntry type_entry(const char* name) {
  return {name, "", sizeof(T), alignof(T), 0};
}
#define GRAINFLOW_TYPE_(T) ::grainflow::type_entry<T>(#T)
#define GRAINFLOW_MEMBER_(T, m) \
  ::grainflow::LayoutEntry{#T, #m, sizeof(T::m), alignof(decltype(T::m)), offsetof(T, m)}

/// The layout fingerprint (compared): every type that crosses the boundary.
constexpr auto sdk_layout() {
  return std::array{
      // The library types, named on their own: a difference there is the library's, not the SDK's.
      type_entry<std::string>("std::string"), type_entry<std::vector<double>>("std::vector<double>"),
      type_entry<std::function<void(std::string_view)>>("std::function<void(std::string_view)>"),
      type_entry<nlohmann::json>("nlohmann::json"), type_entry<std::span<const double>>("std::span<const double>"),
      type_entry<Eigen::Matrix3d>("Eigen::Matrix3d"), type_entry<Eigen::Vector3d>("Eigen::Vector3d"),
      type_entry<Eigen::Index>("Eigen::Index"),
      // manifest.hpp
      GRAINFLOW_TYPE_(PluginKind),
      GRAINFLOW_TYPE_(PluginManifest), GRAINFLOW_MEMBER_(PluginManifest, abi_version),
      GRAINFLOW_MEMBER_(PluginManifest, manifest_size), GRAINFLOW_MEMBER_(PluginManifest, build_fingerprint),
      GRAINFLOW_MEMBER_(PluginManifest, kind), GRAINFLOW_MEMBER_(PluginManifest, name),
      GRAINFLOW_MEMBER_(PluginManifest, version), GRAINFLOW_MEMBER_(PluginManifest, summary),
      GRAINFLOW_MEMBER_(PluginManifest, parameter_schema_json), GRAINFLOW_MEMBER_(PluginManifest, create),
      GRAINFLOW_MEMBER_(PluginManifest, destroy), GRAINFLOW_MEMBER_(PluginManifest, memory_need),
      GRAINFLOW_TYPE_(DomainBox), GRAINFLOW_MEMBER_(DomainBox, min_m), GRAINFLOW_MEMBER_(DomainBox, max_m),
      GRAINFLOW_MEMBER_(DomainBox, dimensions),
      GRAINFLOW_TYPE_(MemoryNeed), GRAINFLOW_MEMBER_(MemoryNeed, cells), GRAINFLOW_MEMBER_(MemoryNeed, bytes_per_cell),
      GRAINFLOW_MEMBER_(MemoryNeed, set_by),
      // model_context.hpp
      GRAINFLOW_TYPE_(ModelContext), GRAINFLOW_MEMBER_(ModelContext, particle_diameter_m),
      GRAINFLOW_MEMBER_(ModelContext, particle_density_kg_per_m3), GRAINFLOW_MEMBER_(ModelContext, gravity_m_per_s2),
      GRAINFLOW_MEMBER_(ModelContext, geometry), GRAINFLOW_MEMBER_(ModelContext, initial_spacing_m),
      GRAINFLOW_MEMBER_(ModelContext, initial_bulk_density_kg_per_m3), GRAINFLOW_MEMBER_(ModelContext, dimensions),
      GRAINFLOW_MEMBER_(ModelContext, with_air), GRAINFLOW_MEMBER_(ModelContext, name),
      GRAINFLOW_MEMBER_(ModelContext, case_directory), GRAINFLOW_MEMBER_(ModelContext, ranks),
      GRAINFLOW_MEMBER_(ModelContext, rank), GRAINFLOW_MEMBER_(ModelContext, mpi_communicator),
      GRAINFLOW_MEMBER_(ModelContext, log_info),
      GRAINFLOW_MEMBER_(ModelContext, log_warning),
      GRAINFLOW_TYPE_(ParameterError),
      // geometry.hpp
      GRAINFLOW_TYPE_(PatchType),
      GRAINFLOW_TYPE_(Patch), GRAINFLOW_MEMBER_(Patch, name), GRAINFLOW_MEMBER_(Patch, type),
      GRAINFLOW_MEMBER_(Patch, normal), GRAINFLOW_MEMBER_(Patch, offset_m), GRAINFLOW_MEMBER_(Patch, vertices_m),
      GRAINFLOW_MEMBER_(Patch, edge_normals), GRAINFLOW_MEMBER_(Patch, edge_offsets_m),
      GRAINFLOW_MEMBER_(Patch, edge_sealed), GRAINFLOW_MEMBER_(Patch, axis), GRAINFLOW_MEMBER_(Patch, face),
      GRAINFLOW_MEMBER_(Patch, removable),
      GRAINFLOW_TYPE_(Geometry), GRAINFLOW_MEMBER_(Geometry, domain_min_m), GRAINFLOW_MEMBER_(Geometry, domain_max_m),
      GRAINFLOW_MEMBER_(Geometry, periodic), GRAINFLOW_MEMBER_(Geometry, dimensions),
      GRAINFLOW_MEMBER_(Geometry, patches), GRAINFLOW_MEMBER_(Geometry, removed),
      // constitutive.hpp
      GRAINFLOW_TYPE_(FieldSpec), GRAINFLOW_MEMBER_(FieldSpec, name), GRAINFLOW_MEMBER_(FieldSpec, components),
      GRAINFLOW_MEMBER_(FieldSpec, unit), GRAINFLOW_MEMBER_(FieldSpec, initial_value),
      GRAINFLOW_MEMBER_(FieldSpec, description),
      GRAINFLOW_TYPE_(MaterialPoint), GRAINFLOW_MEMBER_(MaterialPoint, deformation_gradient),
      GRAINFLOW_MEMBER_(MaterialPoint, velocity_gradient_per_s), GRAINFLOW_MEMBER_(MaterialPoint, bulk_density_kg_per_m3),
      GRAINFLOW_MEMBER_(MaterialPoint, main_direction),
      GRAINFLOW_TYPE_(MaterialResponse), GRAINFLOW_MEMBER_(MaterialResponse, stress_Pa),
      GRAINFLOW_MEMBER_(MaterialResponse, wave_speed_m_per_s), GRAINFLOW_MEMBER_(MaterialResponse, reset_reference),
      GRAINFLOW_TYPE_(SolverChoices), GRAINFLOW_MEMBER_(SolverChoices, integrator),
      GRAINFLOW_MEMBER_(SolverChoices, courant_number), GRAINFLOW_MEMBER_(SolverChoices, deformation_gradient),
      GRAINFLOW_TYPE_(Stabilisation),
      GRAINFLOW_TYPE_(Refusal), GRAINFLOW_MEMBER_(Refusal, sph_key), GRAINFLOW_MEMBER_(Refusal, expected),
      GRAINFLOW_MEMBER_(Refusal, reason),
      GRAINFLOW_TYPE_(ConstitutiveLaw),
      // drag.hpp
      GRAINFLOW_TYPE_(DragState), GRAINFLOW_MEMBER_(DragState, slip_speed_m_per_s),
      GRAINFLOW_MEMBER_(DragState, void_fraction), GRAINFLOW_MEMBER_(DragState, gas_pressure_Pa),
      GRAINFLOW_MEMBER_(DragState, gas_density_kg_per_m3), GRAINFLOW_MEMBER_(DragState, gas_viscosity_Pa_s),
      GRAINFLOW_MEMBER_(DragState, particle_diameter_m),
      GRAINFLOW_TYPE_(DragLaw),
      // air.hpp
      GRAINFLOW_TYPE_(AirGrid), GRAINFLOW_MEMBER_(AirGrid, cells), GRAINFLOW_MEMBER_(AirGrid, cell_size_m),
      GRAINFLOW_MEMBER_(AirGrid, origin_m), GRAINFLOW_MEMBER_(AirGrid, periodic),
      GRAINFLOW_TYPE_(AirCoupling), GRAINFLOW_MEMBER_(AirCoupling, void_fraction),
      GRAINFLOW_MEMBER_(AirCoupling, void_fraction_rate_per_s), GRAINFLOW_MEMBER_(AirCoupling, grain_velocity_m_per_s),
      GRAINFLOW_MEMBER_(AirCoupling, exchange_coefficient_kg_per_m3_s),
      GRAINFLOW_TYPE_(AirStepReport), GRAINFLOW_MEMBER_(AirStepReport, pressure_iterations),
      GRAINFLOW_MEMBER_(AirStepReport, pressure_residual), GRAINFLOW_MEMBER_(AirStepReport, max_divergence_error_per_s),
      GRAINFLOW_TYPE_(AirSolver),
      // boundary.hpp
      GRAINFLOW_TYPE_(ParticleView), GRAINFLOW_MEMBER_(ParticleView, count), GRAINFLOW_MEMBER_(ParticleView, position_m),
      GRAINFLOW_MEMBER_(ParticleView, velocity_m_per_s), GRAINFLOW_MEMBER_(ParticleView, reference_position_m),
      GRAINFLOW_MEMBER_(ParticleView, previous_position_m), GRAINFLOW_MEMBER_(ParticleView, stress_Pa),
      GRAINFLOW_MEMBER_(ParticleView, smoothing_length_m), GRAINFLOW_MEMBER_(ParticleView, bulk_density_kg_per_m3),
      GRAINFLOW_MEMBER_(ParticleView, wall_acceleration_m_per_s2), GRAINFLOW_MEMBER_(ParticleView, time_step_s),
      GRAINFLOW_TYPE_(GhostImage), GRAINFLOW_MEMBER_(GhostImage, position_map),
      GRAINFLOW_MEMBER_(GhostImage, position_offset_m), GRAINFLOW_MEMBER_(GhostImage, velocity_map),
      GRAINFLOW_MEMBER_(GhostImage, mirror_stress), GRAINFLOW_MEMBER_(GhostImage, extrapolate_traction),
      GRAINFLOW_MEMBER_(GhostImage, exerts_wall_force),
      GRAINFLOW_MEMBER_(GhostImage, tag), GRAINFLOW_MEMBER_(GhostImage, wall_patches),
      GRAINFLOW_TYPE_(Ghost), GRAINFLOW_MEMBER_(Ghost, source), GRAINFLOW_MEMBER_(Ghost, image),
      GRAINFLOW_TYPE_(BoundaryStepReport), GRAINFLOW_MEMBER_(BoundaryStepReport, reflected),
      GRAINFLOW_MEMBER_(BoundaryStepReport, damped), GRAINFLOW_MEMBER_(BoundaryStepReport, friction_velocity_loss_m_per_s),
      GRAINFLOW_TYPE_(Boundary),
      // observer.hpp
      GRAINFLOW_TYPE_(FieldSample), GRAINFLOW_MEMBER_(FieldSample, packing_fraction),
      GRAINFLOW_MEMBER_(FieldSample, weight), GRAINFLOW_MEMBER_(FieldSample, velocity_m_per_s),
      GRAINFLOW_MEMBER_(FieldSample, stress_Pa),
      GRAINFLOW_TYPE_(FieldGrid), GRAINFLOW_MEMBER_(FieldGrid, origin_m), GRAINFLOW_MEMBER_(FieldGrid, cell_size_m),
      GRAINFLOW_MEMBER_(FieldGrid, cells), GRAINFLOW_MEMBER_(FieldGrid, samples),
      GRAINFLOW_TYPE_(AirView), GRAINFLOW_MEMBER_(AirView, solver), GRAINFLOW_MEMBER_(AirView, solid_fraction),
      GRAINFLOW_TYPE_(RankReduction), GRAINFLOW_MEMBER_(RankReduction, ranks), GRAINFLOW_MEMBER_(RankReduction, sum),
      GRAINFLOW_MEMBER_(RankReduction, min), GRAINFLOW_MEMBER_(RankReduction, max),
      GRAINFLOW_MEMBER_(RankReduction, gather),
      GRAINFLOW_TYPE_(ObserverView), GRAINFLOW_MEMBER_(ObserverView, time_s), GRAINFLOW_MEMBER_(ObserverView, steps),
      GRAINFLOW_MEMBER_(ObserverView, particles), GRAINFLOW_MEMBER_(ObserverView, particle_mass_kg),
      GRAINFLOW_MEMBER_(ObserverView, total_mass_kg), GRAINFLOW_MEMBER_(ObserverView, geometry),
      GRAINFLOW_MEMBER_(ObserverView, air), GRAINFLOW_MEMBER_(ObserverView, sample),
      GRAINFLOW_MEMBER_(ObserverView, samples), GRAINFLOW_MEMBER_(ObserverView, grid),
      GRAINFLOW_MEMBER_(ObserverView, patch_force_N), GRAINFLOW_MEMBER_(ObserverView, ranks),
      GRAINFLOW_TYPE_(Observer),
  };
}

#undef GRAINFLOW_MEMBER_
#undef GRAINFLOW_TYPE_
#pragma GCC diagnostic pop

}  // namespace grainflow
