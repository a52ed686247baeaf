// Plugin "infinitesimal": the same empirical relations as "almansi" written on the
// infinitesimal strain gamma = (H + H^T)/2, H = F - I, as in the authors' earlier work
// [1, 25]. gamma contains rotation, so a rigid rotation produces stress: the ablation that
// the paper's introduction argues against.

#include <empirical_relations.hpp>

#include <grainflow/plugin.hpp>

#include <Eigen/Dense>
#include <fmt/format.h>

namespace {

struct InfinitesimalStrain {
  /// gamma = (H + H^T)/2, H = F - I; false if F is singular (an inverted deformation).
  static bool of(const Eigen::Matrix3d& F, Eigen::Matrix3d& gamma) {
    if (!(std::abs(F.determinant()) > 1e-6)) return false;
    const Eigen::Matrix3d H = F - Eigen::Matrix3d::Identity();
    gamma = 0.5 * (H + H.transpose());
    return true;
  }

  /// A grain that turns by theta gains a spurious compression of 1 - cos(theta) from gamma;
  /// its stress and wave speed jump within a few steps, and above this Courant number the
  /// step does not follow (docs/model.md section 3, "The infinitesimal strain's rotation").
  static constexpr double kLargestCourantNumber = 0.35;

  static std::optional<grainflow::Refusal> refuse(const grainflow::SolverChoices& solver) {
    if (solver.courant_number <= kLargestCourantNumber) return std::nullopt;
    return grainflow::Refusal{
        "courant_number", fmt::format("at most {}", kLargestCourantNumber),
        "the infinitesimal strain turns a grain's rotation into compression; on the 2-D column collapse a = 4 "
        "the leapfrog at 0.7 goes unstable at 0.21 s and finishes at 0.35, as does the same law on the "
        "rotation-free stretch at 0.7 (docs/model.md section 3)"};
  }
};

using InfinitesimalLaw = grainflow::empirical::Law<InfinitesimalStrain>;

}  // namespace

GRAINFLOW_PLUGIN(InfinitesimalLaw, "infinitesimal", "1.0.0",
                 "Yuu & Umekage empirical relations on the infinitesimal strain (ablation of Almansi)",
                 grainflow::empirical::kParameterSchema)
