// A law of zero stress that tests/CMakeLists.txt builds several ways, each a plugin of its own
// (named by GRAINFLOW_TEST_LAW_NAME), to test what the core refuses or warns of before it calls
// any of a plugin's code: built against edited SDK headers, with libstdc++'s debug mode, for
// another processor, without optimisation.
#include <grainflow/constitutive.hpp>
#include <grainflow/plugin.hpp>

namespace {

class TinyLaw final : public grainflow::ConstitutiveLaw {
 public:
  TinyLaw(const grainflow::ModelContext&, const nlohmann::json&) {}
  std::vector<grainflow::FieldSpec> history_fields() const override { return {}; }
  void evaluate(const grainflow::MaterialPoint&, std::span<const double>, std::span<double>,
                grainflow::MaterialResponse& response) const override {
    response.stress_Pa.setZero();
    response.wave_speed_m_per_s = 100;  // any finite speed: the core takes its time step from it
  }
};

}  // namespace

GRAINFLOW_PLUGIN(TinyLaw, GRAINFLOW_TEST_LAW_NAME, "1.0.0", "A law of zero stress, for the loading tests",
                 R"json({"type": "object", "properties": {}})json")
