// Example plugin "linear_elastic": Hooke's law on the infinitesimal strain,
//   sigma = lambda tr(gamma) I + 2 G gamma,  gamma = (F + F^T)/2 - I,
// with no history. Not a granular law (it carries tension and has no friction): it shows
// the parts every constitutive plugin has.

#include <grainflow/constitutive.hpp>
#include <grainflow/plugin.hpp>

#include <Eigen/Dense>

#include <cmath>

namespace {

// The parameters, declared once: the core validates case files against this schema,
// fills in the defaults, and lists it in `grainflow plugins`.
const char* const kSchema = R"json({
  "type": "object",
  "properties": {
    "youngs_modulus_Pa": {"type": "number", "unit": "Pa", "default": 1.0e7, "exclusiveMinimum": 0,
      "description": "Young's modulus E."},
    "poisson_ratio": {"type": "number", "unit": "1", "default": 0.3, "minimum": 0, "exclusiveMaximum": 0.5,
      "description": "Poisson's ratio nu."}
  }
})json";

class LinearElastic final : public grainflow::ConstitutiveLaw {
 public:
  LinearElastic(const grainflow::ModelContext&, const nlohmann::json& parameters) {
    const double E = parameters.at("youngs_modulus_Pa");
    const double nu = parameters.at("poisson_ratio");
    lambda_ = E * nu / ((1 + nu) * (1 - 2 * nu));
    shear_ = E / (2 * (1 + nu));
  }

  std::vector<grainflow::FieldSpec> history_fields() const override { return {}; }

  void evaluate(const grainflow::MaterialPoint& point, std::span<const double>, std::span<double>,
                grainflow::MaterialResponse& response) const override {
    const Eigen::Matrix3d& F = point.deformation_gradient;
    const Eigen::Matrix3d gamma = 0.5 * (F + F.transpose()) - Eigen::Matrix3d::Identity();
    response.stress_Pa = lambda_ * gamma.trace() * Eigen::Matrix3d::Identity() + 2 * shear_ * gamma;
    response.wave_speed_m_per_s = std::sqrt((lambda_ + 2 * shear_) / point.bulk_density_kg_per_m3);
  }

 private:
  double lambda_ = 0, shear_ = 0;
};

}  // namespace

GRAINFLOW_PLUGIN(LinearElastic, "linear_elastic", "1.0.0", "Hooke's law on the infinitesimal strain (example plugin)",
                 kSchema)
