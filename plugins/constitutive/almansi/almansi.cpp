// Plugin "almansi": the paper's empirical constitutive relations (Eq 1-14) written on the
// Almansi strain Ea = (I - B^-1)/2, B = F F^T (Eq 9-12). Ea excludes rotation, so the law
// is objective: a rigid rotation gives no stress.

#include <empirical_relations.hpp>

#include <grainflow/plugin.hpp>

#include <Eigen/Dense>

namespace {

struct AlmansiStrain {
  /// Ea = (I - B^-1)/2 (Eq 9), B^-1 = (F F^T)^-1 = F^-T F^-1 (Eq 10); false if F is singular.
  static bool of(const Eigen::Matrix3d& F, Eigen::Matrix3d& Ea) {
    Eigen::Matrix3d Finv;
    double det = 0;
    bool invertible = false;
    F.computeInverseAndDetWithCheck(Finv, det, invertible, 1e-6);
    if (!invertible) return false;
    Ea = 0.5 * (Eigen::Matrix3d::Identity() - Finv.transpose() * Finv);
    return true;
  }
};

using AlmansiLaw = grainflow::empirical::Law<AlmansiStrain>;

}  // namespace

GRAINFLOW_PLUGIN(AlmansiLaw, "almansi", "1.0.0",
                 "Yuu & Umekage empirical relations on the Almansi strain (Eq 1-14), objective",
                 grainflow::empirical::kParameterSchema)
