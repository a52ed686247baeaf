#pragma once
// Building a model from a plugin the case chose, with its messages: a plugin's refusal of
// its parameters becomes an InputError naming the case and the JSON path.

#include "case.hpp"
#include "input_error.hpp"

#include <grainflow/model_context.hpp>

#include <fmt/format.h>

#include <string>

namespace grainflow {

template <class Interface>
ModelPtr<Interface> create_model(const ModelChoice& choice, const ModelContext& context, const std::string& source) {
  const PluginManifest* m = choice.plugin->manifest;
  try {
    return ModelPtr<Interface>(static_cast<Interface*>(m->create(context, choice.parameters)),
                               ModelDeleter<Interface>{m->destroy});
  } catch (const ParameterError& e) {
    throw InputError(fmt::format("{}: {}/parameters{}: {}", source, choice.json_path, e.path(), e.what()));
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: {}: the {} plugin \"{}\" refused its parameters: {}", source, choice.json_path,
                                 kind_name(m->kind), m->name, e.what()));
  }
}

}  // namespace grainflow
