// Example plugin "hypoelastic": Hooke's law in rate form, a law that keeps its state as history
// and advances it over every step (docs/plugin-guide.md, "A law in rate form"):
//   d sigma / dt (objective) = lambda tr(D) I + 2 G D.
//
// The idiom (mu_i and drucker_prager use it, docs/model.md section 10): the law asks the core
// to reset the particle's reference at every committed step, so the deformation gradient it
// receives is f, the deformation since the last committed state. It advances that state (here
// the Cauchy stress, stress-free 0) by f = R U (polar decomposition): the stress turns with the
// step's rotation R and takes Hooke's increment of the step's logarithmic strain ln U,
//   sigma = R (sigma_n + lambda tr(ln U) I + 2 G ln U) R^T,
// an incrementally objective update (Hughes & Winget, Int. J. Numer. Meth. Eng. 15, 1980;
// Simo & Hughes, Computational Inelasticity, 1998, chapter 8): a rigid rotation turns the
// stress exactly, and to first order in the step R = I + W dt and ln U = D dt, the Jaumann
// rate. It needs no time step: f is the step's deformation. Not a granular law (it carries
// tension and has no friction).

#include <grainflow/constitutive.hpp>
#include <grainflow/plugin.hpp>

#include <Eigen/Dense>

#include <cmath>

namespace {

const char* const kSchema = R"json({
  "type": "object",
  "properties": {
    "youngs_modulus_Pa": {"type": "number", "unit": "Pa", "default": 1.0e7, "exclusiveMinimum": 0,
      "description": "Young's modulus E."},
    "poisson_ratio": {"type": "number", "unit": "1", "default": 0.3, "minimum": 0, "exclusiveMaximum": 0.5,
      "description": "Poisson's ratio nu."}
  }
})json";

// The history's symmetric tensor as six values, xx yy zz xy yz zx (the core's order for stress).
constexpr int kRow[6] = {0, 1, 2, 0, 1, 2}, kColumn[6] = {0, 1, 2, 1, 2, 0};

class Hypoelastic final : public grainflow::ConstitutiveLaw {
 public:
  Hypoelastic(const grainflow::ModelContext&, const nlohmann::json& parameters) {
    const double E = parameters.at("youngs_modulus_Pa");
    const double nu = parameters.at("poisson_ratio");
    lambda_ = E * nu / ((1 + nu) * (1 - 2 * nu));
    shear_ = E / (2 * (1 + nu));
  }

  // The stress is 0 when stress-free: FieldSpec's one initial value, 0, for all six. A tensor
  // that is the identity at rest (mu_i's b_e) would be stored minus I.
  std::vector<grainflow::FieldSpec> history_fields() const override {
    return {{"committed_stress_Pa", 6, "Pa", 0.0, "Cauchy stress at the last committed step (xx yy zz xy yz zx)"}};
  }

  // Over one step F is all the law may use: the reference is reset at every step, so the
  // half-sphere estimator's F would be the difference of two noisy estimates.
  std::optional<grainflow::Refusal> refuse(const grainflow::SolverChoices& solver) const override {
    if (solver.deformation_gradient != "half_sphere") return std::nullopt;
    return grainflow::Refusal{"deformation_gradient", "\"rate_integration\"",
                              "a law in rate form resets its reference every step, and the half-sphere estimate of "
                              "one step's deformation is noise (docs/model.md section 10)"};
  }

  void evaluate(const grainflow::MaterialPoint& point, std::span<const double> history, std::span<double> next,
                grainflow::MaterialResponse& response) const override {
    const Eigen::Matrix3d& f = point.deformation_gradient;  // since the last committed step
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> squared_stretch;
    squared_stretch.computeDirect(f.transpose() * f);  // U^2
    const Eigen::Matrix3d& axes = squared_stretch.eigenvectors();
    const Eigen::Vector3d stretch = squared_stretch.eigenvalues().cwiseSqrt();
    const Eigen::Matrix3d strain = axes * stretch.array().log().matrix().asDiagonal() * axes.transpose();  // ln U
    const Eigen::Matrix3d rotation = f * (axes * stretch.cwiseInverse().asDiagonal() * axes.transpose());  // f U^-1
    Eigen::Matrix3d committed;
    for (int c = 0; c < 6; ++c) committed(kRow[c], kColumn[c]) = committed(kColumn[c], kRow[c]) = history[c];
    const Eigen::Matrix3d stress =
        rotation *
        (committed + lambda_ * strain.trace() * Eigen::Matrix3d::Identity() + 2 * shear_ * strain) *
        rotation.transpose();
    for (int c = 0; c < 6; ++c) next[c] = stress(kRow[c], kColumn[c]);
    response.stress_Pa = stress;
    response.wave_speed_m_per_s = std::sqrt((lambda_ + 2 * shear_) / point.bulk_density_kg_per_m3);
    response.reset_reference = true;  // acted on when the core commits next: the state is then the new reference
  }

 private:
  double lambda_ = 0, shear_ = 0;
};

}  // namespace

GRAINFLOW_PLUGIN(Hypoelastic, "hypoelastic", "1.0.0",
                 "Hooke's law in rate form, objective over each step (example plugin)", kSchema)
