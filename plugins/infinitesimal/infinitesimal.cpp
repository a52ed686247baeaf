// Plugin "infinitesimal": the same empirical relations as "almansi" written on the
// infinitesimal strain gamma = (H + H^T)/2, H = F - I, as in the authors' earlier work
// [1, 25]. gamma contains rotation, so a rigid rotation produces stress: the ablation that
// the paper's introduction argues against.

#include <empirical_relations.hpp>

#include <grainflow/plugin.hpp>

#include <Eigen/Dense>

namespace {

struct InfinitesimalStrain {
  /// gamma = (H + H^T)/2, H = F - I; false if F is singular (an inverted deformation).
  static bool of(const Eigen::Matrix3d& F, Eigen::Matrix3d& gamma) {
    if (!(std::abs(F.determinant()) > 1e-6)) return false;
    const Eigen::Matrix3d H = F - Eigen::Matrix3d::Identity();
    gamma = 0.5 * (H + H.transpose());
    return true;
  }
};

using InfinitesimalLaw = grainflow::empirical::Law<InfinitesimalStrain>;

}  // namespace

GRAINFLOW_PLUGIN(InfinitesimalLaw, "infinitesimal", "1.0.0",
                 "Yuu & Umekage empirical relations on the infinitesimal strain (ablation of Almansi)",
                 grainflow::empirical::kParameterSchema)
