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

TEST_CASE("a library built for another plugin ABI is refused, naming where its folder was named, the file and both versions") {
  PluginRegistry r;
  const std::string message = test::load_refusal(r, test::stale_dir() / "stale_abi", "case.json: /plugin_path/1");
  CHECK(message.rfind("case.json: /plugin_path/1: plugin library ", 0) == 0);
  CHECK(message.find((test::stale_dir() / "stale_abi" / "test_stale_abi.so").string()) != std::string::npos);
  CHECK(message.find("ABI version 999") != std::string::npos);
  CHECK(message.find("ABI version " + std::to_string(GRAINFLOW_PLUGIN_ABI_VERSION)) != std::string::npos);
  CHECK(r.plugins().empty());
}

TEST_CASE("a library with another build fingerprint is refused, naming the file and both fingerprints") {
  PluginRegistry r;
  const std::string message = test::load_refusal(r, test::stale_dir() / "wrong_fingerprint", "test");
  CHECK(message.find("test_wrong_fingerprint.so") != std::string::npos);
  CHECK(message.find("gcc 4.8.0") != std::string::npos);
  CHECK(message.find(GRAINFLOW_BUILD_FINGERPRINT) != std::string::npos);
  CHECK(r.plugins().empty());
}

TEST_CASE("the same plugin reached through two folders loads once; a missing folder is refused") {
  PluginRegistry r;
  r.load_folder(test::plugin_dir(), "test");
  r.load_folder(test::plugin_dir() / ".", "test");
  CHECK(r.names(PluginKind::constitutive).size() == 4);
  CHECK_THROWS_WITH_AS(r.load_folder(test::plugin_dir() / "no-such-folder", "test"),
                       doctest::Contains("test: expected a folder of plugin libraries, found nothing"), InputError);
}

TEST_CASE("a plugin library or folder that others may write is refused before it is opened; every library opened is listed with its SHA-256") {
  namespace fs = std::filesystem;
  test::TempDir dir("grainflow-trust");
  const fs::path folder = dir.path() / "plugins";
  fs::create_directories(folder);
  const fs::path library = folder / "almansi.so";
  fs::copy_file(test::plugin_dir() / "almansi.so", library);
  const auto owner_only = fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                          fs::perms::others_read | fs::perms::others_exec;  // 755
  fs::permissions(folder, owner_only);
  fs::permissions(library, owner_only);
  SUBCASE("a library the group may write") {
    fs::permissions(library, fs::perms::group_write, fs::perm_options::add);
    PluginRegistry r;
    CHECK_THROWS_WITH_AS(r.load_folder(folder, "test"), doctest::Contains("chmod go-w"), InputError);
    CHECK(r.opened_libraries().empty());
  }
  SUBCASE("a folder anyone may write") {
    fs::permissions(folder, fs::perms::others_write, fs::perm_options::add);
    PluginRegistry r;
    CHECK_THROWS_WITH_AS(r.load_folder(folder, "GRAINFLOW_PLUGIN_PATH"),
                         doctest::Contains("GRAINFLOW_PLUGIN_PATH: expected a folder only its owner"), InputError);
  }
  SUBCASE("a trusted library: opened, with the SHA-256 that sha256sum gives") {
    PluginRegistry r;
    r.load_folder(folder, "test");
    REQUIRE(r.opened_libraries().size() == 1);
    const test::CommandResult sum = test::run_program("sha256sum", "'" + library.string() + "'");
    REQUIRE(sum.output.size() > 64);
    CHECK(r.opened_libraries()[0].sha256 == sum.output.substr(0, 64));
    CHECK(r.find(PluginKind::constitutive, "almansi")->sha256 == sum.output.substr(0, 64));
  }
}

// The guide's rule for parameter schemas (docs/plugin-guide.md, "The parameter schema"; issue
// 37, item 4): a parameter with neither a default nor a place in "required" (nor an "absent"
// saying what the model does without it) is refused when the plugin is loaded, before any case
// chooses it. The shipped plugins all pass: test::registry() loads every one of them.
TEST_CASE("a plugin whose schema gives a parameter no default and no place in required is refused when it is loaded, naming the file and the parameter") {
  PluginRegistry r;
  const std::string message = test::load_refusal(r, test::stale_dir() / "schema_without_default", "case.json: /plugin_path/0");
  INFO(message);
  CHECK(message.rfind("case.json: /plugin_path/0: plugin library ", 0) == 0);
  CHECK(message.find((test::stale_dir() / "schema_without_default" / "test_schema_without_default.so").string()) !=
        std::string::npos);
  CHECK(message.find("parameter schema /properties/youngs_modulus_Pa: expected a \"default\", a place in \"required\"") !=
        std::string::npos);
  CHECK(r.plugins().empty());
}
