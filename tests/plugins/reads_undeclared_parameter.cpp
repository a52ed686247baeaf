// A plugin whose schema passes the guide's rule but whose constructor reads a parameter the
// schema does not declare, with nlohmann_json's at(): it throws json::out_of_range (403)
// inside create(). The core must turn that into an InputError naming the plugin, the case's
// /constitutive/parameters and the key, never the raw "[json.exception.out_of_range.403]"
// (issue 37, item 4).
#include <grainflow/constitutive.hpp>
#include <grainflow/plugin.hpp>

namespace {

const char* const kSchema = R"json({
  "type": "object",
  "properties": {
    "poisson_ratio": {"type": "number", "unit": "1", "default": 0.3, "description": "Poisson's ratio."}
  }
})json";

class ReadsUndeclaredParameter final : public grainflow::ConstitutiveLaw {
 public:
  ReadsUndeclaredParameter(const grainflow::ModelContext&, const nlohmann::json& parameters) {
    parameters.at("youngs_modulus_Pa").get<double>();  // throws: the case cannot have it
  }
  std::vector<grainflow::FieldSpec> history_fields() const override { return {}; }
  void evaluate(const grainflow::MaterialPoint&, std::span<const double>, std::span<double>,
                grainflow::MaterialResponse&) const override {}
};

}  // namespace

GRAINFLOW_PLUGIN(ReadsUndeclaredParameter, "reads_undeclared_parameter", "0.0.1",
                 "Reads a parameter its schema does not declare (test)", kSchema)
