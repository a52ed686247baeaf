// Plugin "almansi": the paper's empirical constitutive relations (Eq 1-14) written on the
// Almansi strain Ea = (I - B^-1)/2, B = F F^T (Eq 9-12). Ea excludes rotation, so the law
// is objective: a rigid rotation gives no stress.

#include <empirical_relations.hpp>

#include <grainflow/plugin.hpp>

#include <Eigen/Dense>

namespace {

struct AlmansiStrain {
  static bool degenerate(const Eigen::Matrix3d& F) { return !(std::abs(F.determinant()) > 1e-6); }
  static Eigen::Matrix3d of(const Eigen::Matrix3d& F) {
    // B^-1 = (F F^T)^-1 = F^-T F^-1 (Eq 10): one 3x3 inverse, the product symmetric.
    const Eigen::Matrix3d Finv = F.inverse();
    const Eigen::Matrix3d B_inverse = Finv.transpose() * Finv;
    return 0.5 * (Eigen::Matrix3d::Identity() - B_inverse);  // Eq 9
  }
};

using AlmansiLaw = grainflow::empirical::Law<AlmansiStrain>;

}  // namespace

GRAINFLOW_PLUGIN(AlmansiLaw, "almansi", "1.0.0",
                 "Yuu & Umekage empirical relations on the Almansi strain (Eq 1-14), objective",
                 grainflow::empirical::kParameterSchema)
