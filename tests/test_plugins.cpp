// Plugin loading and the refusal of incompatible libraries.
#include "input_error.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

using namespace grainflow;

TEST_CASE("the build's plugins load with their kinds, names and parameter schemas") {
  PluginRegistry& r = test::registry();
  CHECK(r.names(PluginKind::constitutive) ==
        std::vector<std::string>{"almansi", "drucker_prager", "infinitesimal", "mu_i"});
  CHECK(r.names(PluginKind::boundary) == std::vector<std::string>{"mirror_walls"});
  const LoadedPlugin* almansi = r.find(PluginKind::constitutive, "almansi");
  REQUIRE(almansi != nullptr);
  CHECK(almansi->manifest->abi_version == GRAINFLOW_PLUGIN_ABI_VERSION);
  CHECK(std::string(almansi->manifest->build_fingerprint) == GRAINFLOW_BUILD_FINGERPRINT);
  CHECK(almansi->parameter_schema["properties"]["A1_0_Pa"]["unit"] == "Pa");
  CHECK(r.find(PluginKind::boundary, "almansi") == nullptr);
}

TEST_CASE("a library built for another plugin ABI is refused, naming the file and both versions") {
  PluginRegistry r;
  std::string message;
  try {
    r.load_folder(test::stale_dir() / "stale_abi");
  } catch (const InputError& e) {
    message = e.what();
  }
  CHECK(message.find((test::stale_dir() / "stale_abi" / "test_stale_abi.so").string()) != std::string::npos);
  CHECK(message.find("ABI version 999") != std::string::npos);
  CHECK(message.find("ABI version " + std::to_string(GRAINFLOW_PLUGIN_ABI_VERSION)) != std::string::npos);
  CHECK(r.plugins().empty());
}

TEST_CASE("a library with another build fingerprint is refused, naming the file and both fingerprints") {
  PluginRegistry r;
  std::string message;
  try {
    r.load_folder(test::stale_dir() / "wrong_fingerprint");
  } catch (const InputError& e) {
    message = e.what();
  }
  CHECK(message.find("test_wrong_fingerprint.so") != std::string::npos);
  CHECK(message.find("gcc 4.8.0") != std::string::npos);
  CHECK(message.find(GRAINFLOW_BUILD_FINGERPRINT) != std::string::npos);
  CHECK(r.plugins().empty());
}

TEST_CASE("the same plugin reached through two folders loads once, and a missing folder is skipped") {
  PluginRegistry r;
  r.load_folder(test::plugin_dir());
  r.load_folder(test::plugin_dir() / "." );
  r.load_folder(test::plugin_dir() / "no-such-folder");
  CHECK(r.names(PluginKind::constitutive).size() == 4);
}
