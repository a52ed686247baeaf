#pragma once
// Building a model from a plugin the case chose, and asking it what it will take, with their
// messages: a plugin's refusal of its parameters becomes an InputError naming the case and the
// JSON path.

#include "case.hpp"
#include "input_error.hpp"

#include <grainflow/model_context.hpp>

#include <fmt/format.h>

#include <string>

namespace grainflow {

/// Calls a function of the plugin a case chose (its factory, its memory estimate), with the
/// plugin's refusals of its parameters made InputErrors naming the case and the JSON path.
template <class Call>
auto call_plugin(const ModelChoice& choice, const std::string& source, Call call) -> decltype(call()) {
  const PluginManifest* m = choice.plugin->manifest;
  try {
    return call();
  } catch (const ParameterError& e) {
    throw InputError(fmt::format("{}: {}/parameters{}: {}", source, choice.json_path, e.path(), e.what()));
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: {}: the {} plugin \"{}\" refused its parameters: {}", source, choice.json_path,
                                 kind_name(m->kind), m->name, e.what()));
  }
}

template <class Interface>
ModelPtr<Interface> create_model(const ModelChoice& choice, const ModelContext& context, const std::string& source) {
  const PluginManifest* m = choice.plugin->manifest;
  return call_plugin(choice, source, [&] {
    return ModelPtr<Interface>(static_cast<Interface*>(m->create(context, choice.parameters)),
                               ModelDeleter<Interface>{m->destroy});
  });
}

}  // namespace grainflow
