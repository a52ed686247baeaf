// An example observer, built out of tree against the installed grainflow SDK
// (docs/plugin-guide.md, "An observer"): the height of the grains' centre of mass against
// gravity, as a column of series.csv, and how far it fell, in summary.json.

#include <grainflow/observer.hpp>
#include <grainflow/plugin.hpp>

namespace {

const char* const kSchema = R"json({"type": "object", "properties": {}})json";

class CentreOfMass final : public grainflow::Observer {
 public:
  CentreOfMass(const grainflow::ModelContext& context, const nlohmann::json&)
      : name_(context.name), up_(-context.gravity_m_per_s2.normalized()) {}

  std::vector<std::string> columns() const override { return {name_ + "_height_m"}; }

  void start(const grainflow::ObserverView& view) override { initial_m_ = height_m(view); }
  void row(const grainflow::ObserverView& view, std::vector<double>& values) override {
    values.push_back(height_m(view));
  }
  nlohmann::json summary(const grainflow::ObserverView& view) const override {
    return {{"initial_height_m", initial_m_}, {"height_m", height_m(view)}, {"drop_m", initial_m_ - height_m(view)}};
  }
  nlohmann::json save_state() const override { return {{"initial_height_m", initial_m_}}; }
  void restore_state(const nlohmann::json& state) override { initial_m_ = state.at("initial_height_m"); }

 private:
  /// The mean over the particles (all of one mass) of the position along `up_` [m].
  double height_m(const grainflow::ObserverView& view) const {
    double sum = 0;
    for (std::size_t i = 0; i < view.particles.count; ++i) sum += view.particles.position(i).dot(up_);
    return view.particles.count > 0 ? sum / double(view.particles.count) : 0.0;
  }

  std::string name_;
  Eigen::Vector3d up_;
  double initial_m_ = 0;
};

}  // namespace

GRAINFLOW_PLUGIN(CentreOfMass, "centre_of_mass", "1.0.0", "Height of the grains' centre of mass against gravity",
                 kSchema)
