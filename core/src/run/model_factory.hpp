#pragma once
// Building a model from a plugin the case chose, and asking it what it will take, with their
// messages: a plugin's refusal of its parameters becomes an InputError naming the case and the
// JSON path.

#include "case.hpp"
#include "input_error.hpp"

#include <grainflow/model_context.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <string>

namespace grainflow {

/// What a plugin's create() met reading its parameters with nlohmann_json (a key it reads
/// that is not there, a value of another type than it reads), said without the library's
/// "[json.exception.out_of_range.403]": the parameters passed the plugin's own schema, so the
/// plugin reads what its schema does not declare (issue 37).
inline std::string parameter_read_error(const ModelChoice& choice, const std::string& source,
                                        const nlohmann::json::exception& e) {
  const PluginManifest* m = choice.plugin->manifest;
  const std::string what = e.what();
  const std::string text = what.substr(what.find("] ") == std::string::npos ? 0 : what.find("] ") + 2);
  const std::string plugin = fmt::format("the {} plugin \"{}\" ({})", kind_name(m->kind), m->name,
                                         choice.plugin->file.string());
  const std::size_t key_at = text.find("key '"), key_end = text.rfind("' not found");
  if (e.id == 403 && key_at != std::string::npos && key_end != std::string::npos && key_end > key_at + 5)
    return fmt::format("{}: {}/parameters: {} reads the key \"{}\", which is not there: its parameter schema must "
                       "declare it with a \"default\" or in \"required\" (docs/plugin-guide.md, \"The parameter "
                       "schema\"); the plugin's author must mend it",
                       source, choice.json_path, plugin, text.substr(key_at + 5, key_end - key_at - 5));
  return fmt::format("{}: {}/parameters: {} could not read its parameters: {} (it reads them otherwise than its "
                     "parameter schema declares them; the plugin's author must mend it)",
                     source, choice.json_path, plugin, text);
}

/// Calls a function of the plugin a case chose (its factory, its memory estimate), with the
/// plugin's refusals of its parameters made InputErrors naming the case and the JSON path.
template <class Call>
auto call_plugin(const ModelChoice& choice, const std::string& source, Call call) -> decltype(call()) {
  const PluginManifest* m = choice.plugin->manifest;
  try {
    return call();
  } catch (const ParameterError& e) {
    throw InputError(fmt::format("{}: {}/parameters{}: {}", source, choice.json_path, e.path(), e.what()));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(parameter_read_error(choice, source, e));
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
