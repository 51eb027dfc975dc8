// Scene files: schema errors carry file:line, --set overrides, defaults and units.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "sim/scene.hpp"

namespace {
using ::testing::HasSubstr;
using tx::sim::parse_scene;

const char* kScene = R"(name = "t"
[sample]
height = "20 mm"
diameter = "10mm"
[grains]
void_ratio = 0.65
d50 = "1.7mm"
density = "2650 kg/m3"
[materials.grain_grain]
youngs_modulus = "70GPa"
friction = 0.2
[lateral]
model = "rigid_servo_cylinder"
[loading]
confining_pressure = "60kPa"
shear_velocity = "0.05 m/s"
target_axial_strain = 0.1
)";

std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    parse_scene(text, "s.toml", sets);
  } catch (const tx::InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Scene, ParsesUnitsAndDefaults) {
  const tx::sim::Scene s = parse_scene(kScene, "s.toml");
  EXPECT_DOUBLE_EQ(s.height, 0.02);
  EXPECT_DOUBLE_EQ(s.diameter, 0.01);
  EXPECT_DOUBLE_EQ(s.d50, 1.7e-3);
  EXPECT_DOUBLE_EQ(s.confining_pressure, 60e3);
  EXPECT_DOUBLE_EQ(s.grain_grain.youngs_modulus, 70e9);
  EXPECT_DOUBLE_EQ(s.grain_platen.youngs_modulus, 210e9);  // default
  EXPECT_DOUBLE_EQ(s.skin, 0.15 * 1.7e-3);
  EXPECT_EQ(s.lateral_model, "rigid_servo_cylinder");
  EXPECT_EQ(s.location("loading.confining_pressure"), "s.toml:15");
}

TEST(Scene, UnknownKeyNamesLineAndSuggestion) {
  std::string t = kScene;
  t.replace(t.find("friction = 0.2"), 14, "frcition = 0.2");
  const std::string e = error_of(t);
  EXPECT_THAT(e, HasSubstr("s.toml:11"));
  EXPECT_THAT(e, HasSubstr("unknown key 'materials.grain_grain.frcition'"));
  EXPECT_THAT(e, HasSubstr("did you mean 'materials.grain_grain.friction'"));
}

TEST(Scene, UnknownTableIsAnError) {
  const std::string e = error_of(std::string(kScene) + "[membrain]\nthickness = 1\n");
  EXPECT_THAT(e, HasSubstr("s.toml:18"));
  EXPECT_THAT(e, HasSubstr("did you mean 'membrane'"));
}

TEST(Scene, DuplicateKeyNamesLine) {
  std::string t = kScene;
  t.insert(t.find("d50"), "void_ratio = 0.7\n");
  const std::string e = error_of(t);
  EXPECT_THAT(e, HasSubstr("s.toml:7"));
  EXPECT_THAT(e, HasSubstr("duplicate"));
}

TEST(Scene, MissingRequiredKeyNamesTableLine) {
  std::string t = kScene;
  t.erase(t.find("density = \"2650 kg/m3\"\n"), 23);
  const std::string e = error_of(t);
  EXPECT_THAT(e, HasSubstr("s.toml:5"));  // the [grains] table
  EXPECT_THAT(e, HasSubstr("missing required key 'grains.density'"));
}

TEST(Scene, NegativeSizeIsRejectedWithLine) {
  std::string t = kScene;
  t.replace(t.find("\"1.7mm\""), 7, "\"-0.85mm\"");
  const std::string e = error_of(t);
  EXPECT_THAT(e, HasSubstr("s.toml:7"));
  EXPECT_THAT(e, HasSubstr("grains.d50 = -0.85mm: must be > 0 m"));
}

TEST(Scene, WrongDimensionIsRejected) {
  std::string t = kScene;
  t.replace(t.find("\"60kPa\""), 7, "\"60 mm\"");
  EXPECT_THAT(error_of(t), HasSubstr("s.toml:15"));
}

TEST(Scene, SetOverridesAndItsErrorsNameSet) {
  const tx::sim::Scene s =
      parse_scene(kScene, "s.toml", {"loading.confining_pressure=300kPa", "lateral.model = faceted"});
  EXPECT_DOUBLE_EQ(s.confining_pressure, 300e3);
  EXPECT_EQ(s.lateral_model, "faceted");
  EXPECT_EQ(s.location("loading.confining_pressure"), "--set");
  EXPECT_THAT(error_of(kScene, {"loading.confining_presure=1kPa"}), HasSubstr("--set: unknown key"));
  EXPECT_THAT(error_of(kScene, {"sample.height=-1mm"}), HasSubstr("--set: sample.height = -1mm: must be > 0"));
  EXPECT_THAT(error_of(kScene, {"lateral.model=rubber"}),
              HasSubstr("must be one of rigid_servo_cylinder|faceted|bonded"));
}

TEST(Scene, SchemaListsEveryKeyWithUnit) {
  const std::string t = tx::sim::scene_schema_text();
  EXPECT_THAT(t, HasSubstr("loading.confining_pressure [Pa] (0, inf) (required)"));
  EXPECT_THAT(t, HasSubstr("membrane.thickness [m]"));
}

}  // namespace

namespace {
TEST(Scene, FacetedLayersDoNotSetTheBondedRings) {
  // the bundled scene has the faceted membrane with 12 layers; switched to the bonded lattice
  // it must derive its rings from the sphere radius (12 rings left gaps wider than grains)
  const std::string path = std::string(TX_SOURCE_DIR) + "/sample_data/scenes/default_sand.toml";
  const tx::sim::Scene faceted = tx::sim::load_scene(path);
  EXPECT_EQ(faceted.membrane.layers, 12);
  EXPECT_EQ(faceted.membrane.rings, 0);
  const tx::sim::Scene bonded = tx::sim::load_scene(path, {"lateral.model=bonded"});
  EXPECT_EQ(bonded.membrane.rings, 0);  // the bonded factory reads rings only
  const tx::sim::Scene coarse = tx::sim::load_scene(path, {"lateral.model=bonded", "membrane.rings=9"});
  EXPECT_EQ(coarse.membrane.rings, 9);
  EXPECT_EQ(coarse.membrane.layers, 12);  // the faceted key, not used by the bonded lattice
}
}  // namespace

// Issue 16: a quantity string without a unit is ambiguous ("60" kPa or Pa?) and refused, in
// the file and in --set; a TOML number stays SI (documented) and 0 needs no unit.
TEST(Scene, AQuantityStringWithoutAUnitIsRefused) {
  std::string text = kScene;
  text.replace(text.find("\"60kPa\""), 7, "\"60\"");
  EXPECT_THAT(error_of(text), HasSubstr("s.toml:15: loading.confining_pressure: '60': a unit of pressure is required"));
  EXPECT_THAT(error_of(kScene, {"loading.shear_velocity=0.05"}),
              HasSubstr("--set: loading.shear_velocity: '0.05': a unit of velocity is required"));
  EXPECT_EQ(
      parse_scene(kScene, "s.toml", {"numerics.timestep=0", "loading.target_axial_strain=0.2"}).target_axial_strain,
      0.2);
  std::string number = kScene;
  number.replace(number.find("\"60kPa\""), 7, "60000");
  EXPECT_EQ(parse_scene(number, "s.toml").confining_pressure, 60000.0);
}

TEST(Scene, AFolderOrAnEmptyFileIsNamedAsSuch) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("tx_scene_dir_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  auto load_error = [](const std::filesystem::path& p) {
    try {
      tx::sim::load_scene(p);
    } catch (const tx::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(load_error(d), d.string() + ": is a directory, expected a scene file (TOML)");
  std::ofstream(d / "empty.toml") << "\n  \n";
  EXPECT_THAT(load_error(d / "empty.toml"), HasSubstr("empty.toml: empty scene file"));
  EXPECT_THAT(load_error(d / "missing.toml"), HasSubstr("missing.toml: no such scene file"));
  std::filesystem::remove_all(d);
}
