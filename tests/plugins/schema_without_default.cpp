// A plugin whose parameter schema breaks the guide's rule (docs/plugin-guide.md, "The
// parameter schema"): youngs_modulus_Pa has a type and a unit but neither a default nor a
// place in "required" (issue 37, item 4). The core must refuse it when it loads it, naming the
// file and /properties/youngs_modulus_Pa; its model is never built.
#include <grainflow/constitutive.hpp>
#include <grainflow/plugin.hpp>

#include <cstdlib>

namespace {

const char* const kSchema = R"json({
  "type": "object",
  "properties": {
    "poisson_ratio": {"type": "number", "unit": "1", "default": 0.3, "description": "Poisson's ratio."},
    "youngs_modulus_Pa": {"type": "number", "unit": "Pa", "exclusiveMinimum": 0, "description": "Young's modulus."}
  }
})json";

class SchemaWithoutDefault final : public grainflow::ConstitutiveLaw {
 public:
  SchemaWithoutDefault(const grainflow::ModelContext&, const nlohmann::json&) { std::abort(); }  // never built
  std::vector<grainflow::FieldSpec> history_fields() const override { return {}; }
  void evaluate(const grainflow::MaterialPoint&, std::span<const double>, std::span<double>,
                grainflow::MaterialResponse&) const override {}
};

}  // namespace

GRAINFLOW_PLUGIN(SchemaWithoutDefault, "schema_without_default", "0.0.1", "A schema without a default (test)", kSchema)
