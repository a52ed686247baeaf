#include "observer_set.hpp"

#include "input_error.hpp"
#include "model_factory.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>

namespace grainflow {

using nlohmann::json;

ObserverSet::ObserverSet(const ResolvedCase& resolved, ModelContext context,
                         const std::vector<std::string>& core_columns,
                         const std::vector<std::string>& core_summary_keys) {
  const auto taken = [](const std::vector<std::string>& list, const std::string& name) {
    return std::find(list.begin(), list.end(), name) != list.end();
  };
  std::vector<std::string> names, all_columns = core_columns;
  for (const ModelChoice& choice : resolved.observers) {
    if (taken(names, choice.name) || taken(core_summary_keys, choice.name))
      throw InputError(fmt::format("{}: {}/name: expected a name that no other observer and no entry of summary.json "
                                   "has, found \"{}\"{}",
                                   resolved.source, choice.json_path, choice.name,
                                   taken(names, choice.name) ? " twice (give each its own \"name\")" : ""));
    names.push_back(choice.name);
    context.name = choice.name;
    Entry entry{choice.name, create_model<Observer>(choice, context, resolved.source)};
    for (const std::string& column : entry.model->columns()) {
      if (taken(all_columns, column))
        throw InputError(fmt::format("{}: {}: the observer \"{}\" writes the column \"{}\" of series.csv, which "
                                     "another observer or the core writes too; give it another \"name\"",
                                     resolved.source, choice.json_path, choice.name, column));
      all_columns.push_back(column);
      columns_.push_back(column);
    }
    observers_.push_back(std::move(entry));
  }
}

bool ObserverSet::uses_patch_forces() const {
  for (const auto& o : observers_)
    if (o.model->uses_patch_forces()) return true;
  return false;
}

void ObserverSet::start(const ObserverView& view) {
  for (auto& o : observers_) o.model->start(view);
}

void ObserverSet::after_step(const ObserverView& view) {
  for (auto& o : observers_) o.model->after_step(view);
}

void ObserverSet::append_row(const ObserverView& view, std::vector<double>& values) {
  for (auto& o : observers_) {
    const std::size_t before = values.size();
    o.model->row(view, values);
    const std::size_t expected = o.model->columns().size();
    if (values.size() - before != expected)
      throw std::logic_error(fmt::format("the observer \"{}\" gave {} values for its {} columns", o.name,
                                         values.size() - before, expected));
  }
}

void ObserverSet::add_summaries(const ObserverView& view, json& summary) const {
  for (const auto& o : observers_) summary[o.name] = o.model->summary(view);
}

json ObserverSet::save_state() const {
  json states = json::object();
  for (const auto& o : observers_) states[o.name] = o.model->save_state();
  return states;
}

void ObserverSet::restore_state(const json& states, const ObserverView& view, const std::filesystem::path& file) {
  for (auto& o : observers_) {
    if (states.contains(o.name)) {
      o.model->restore_state(states[o.name]);
    } else {
      spdlog::info("{}: no state of the observer \"{}\"; it measures from t = {:.6f} s", file.string(), o.name,
                   view.time_s);
      o.model->start(view);
    }
  }
}

}  // namespace grainflow
