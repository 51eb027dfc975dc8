// The registry of lateral boundaries: one row each, unknown names named at their line, the
// typed lateral stress, and model parameter errors reported at the scene key's file:line.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "sim/driver.hpp"
#include "sim/lateral_boundaries.hpp"
#include "sim/rigid_cylinder.hpp"

namespace {
using ::testing::HasSubstr;
using ::testing::StartsWith;
namespace fs = std::filesystem;

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Line (1-based) of the first line of `text` starting with `prefix`.
int line_of(const std::string& text, const std::string& prefix) {
  std::istringstream in(text);
  std::string l;
  for (int n = 1; std::getline(in, l); ++n)
    if (l.rfind(prefix, 0) == 0) return n;
  return -1;
}

TEST(LateralBoundaries, OneRowPerModelAndUnknownNamesAreErrorsAtTheirLine) {
  std::set<std::string> scene_names, run_names;
  for (const tx::sim::LateralBoundaryModel& m : tx::sim::lateral_boundary_models()) {
    EXPECT_TRUE(scene_names.insert(std::string(m.scene_name)).second) << m.scene_name;
    EXPECT_TRUE(run_names.insert(std::string(m.run_name)).second) << m.run_name;
    EXPECT_EQ(&tx::sim::lateral_boundary_model(m.scene_name, "x"), &m);
  }
  EXPECT_EQ(scene_names, (std::set<std::string>{"rigid_servo_cylinder", "faceted", "bonded"}));
  EXPECT_EQ(tx::sim::lateral_boundary_choices(), "rigid_servo_cylinder|faceted|bonded");
  EXPECT_FALSE(tx::sim::lateral_boundary_model("rigid_servo_cylinder", "x").membrane);
  EXPECT_TRUE(tx::sim::lateral_boundary_model("faceted", "x").membrane);
  EXPECT_TRUE(tx::sim::lateral_boundary_model("bonded", "x").membrane);
  try {
    (void)tx::sim::lateral_boundary_model("faceted_membrane", "scene.toml:31");  // a run name, not a scene name
    FAIL() << "unknown name accepted";
  } catch (const tx::InputError& e) {
    EXPECT_THAT(std::string(e.what()),
                StartsWith("scene.toml:31: lateral.model = faceted_membrane: unknown lateral boundary"));
    EXPECT_THAT(std::string(e.what()), HasSubstr("rigid_servo_cylinder|faceted|bonded"));
  }
  // in a scene file: the line of the key
  const std::string path = std::string(TX_SOURCE_DIR) + "/sample_data/faceted/tiny_faceted.toml";
  std::string text = read(path);
  text.replace(text.find("model = \"faceted\""), 17, "model = \"rubber\"");
  try {
    (void)tx::sim::parse_scene(text, "tiny.toml");
    FAIL() << "lateral.model = rubber accepted";
  } catch (const tx::InputError& e) {
    EXPECT_THAT(std::string(e.what()), StartsWith("tiny.toml:" + std::to_string(line_of(text, "model = \"rubber\"")) +
                                                  ": lateral.model = rubber"));
  }
}

TEST(LateralBoundaries, EveryRowBuildsItsBoundaryAndItsLateralStressIsTyped) {
  const std::string path = std::string(TX_SOURCE_DIR) + "/sample_data/faceted/tiny_faceted.toml";
  for (const tx::sim::LateralBoundaryModel& m : tx::sim::lateral_boundary_models()) {
    const tx::sim::Scene s =
        tx::sim::load_scene(path, {"lateral.model=" + std::string(m.scene_name), "membrane.sphere_radius=0.5mm"});
    const tx::sim::BoundarySetup setup{s, tx::sim::MembraneGeometry{s.diameter / 2, 0, s.height},
                                       tx::sim::scene_contact_law(s, s.grain_membrane)};
    std::unique_ptr<tx::sim::LateralBoundary> b = m.make(setup);
    EXPECT_EQ(b->name(), m.run_name);
    // one grain pressed against the boundary's inner side
    const double r = 1e-3, rb = b->mean_radius();
    tx::Matrix3X x(3, 1), v = tx::Matrix3X::Zero(3, 1), f = tx::Matrix3X::Zero(3, 1);
    x.col(0) = Eigen::Vector3d(rb - r + 0.2e-3, 0, s.height / 2);  // deep enough to reach the bonded spheres
    Eigen::VectorXd rad(1);
    rad << r;
    b->set_pressure(45e3);
    b->compute_forces(tx::sim::GrainsRef{x, v, rad, f}, tx::sim::PlatensRef{0, s.height, 0, 0});
    tx::Frame frame;
    b->record(frame);
    EXPECT_EQ(frame.membrane.has_value(), m.membrane) << m.scene_name;
    EXPECT_LT(f(0, 0), 0) << m.scene_name << ": the grain is pushed inwards";
    if (m.membrane) {
      EXPECT_EQ(b->lateral_stress(), 45e3) << "a membrane applies the fluid pressure";
    } else {
      const auto& wall = dynamic_cast<const tx::sim::RigidServoCylinder&>(*b);
      EXPECT_DOUBLE_EQ(b->lateral_stress(), wall.radial_force() / (2 * M_PI * rb * s.height));
      EXPECT_GT(b->lateral_stress(), 0);
      std::map<std::string, double> diag;
      b->diagnostics(diag);
      EXPECT_EQ(diag.at("wall_pressure"), b->lateral_stress());  // the frame scalar stays
    }
  }
}

/// Runs one step of `text` written to a file; returns the error message.
std::string run_error(const std::string& text, const std::string& name, const std::vector<std::string>& sets = {}) {
  const fs::path scene = fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".toml");
  std::ofstream(scene) << text;
  tx::sim::SimulationOptions o;
  o.output = fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".h5");
  o.quiet = true;
  o.max_steps = 1;
  std::string what = "no error";
  try {
    (void)tx::sim::run_simulation(tx::sim::load_scene(scene, sets), o);
  } catch (const tx::InputError& e) {
    what = e.what();
  }
  fs::remove(scene);
  fs::remove(o.output.string() + ".partial");
  return what;
}

TEST(LateralBoundaries, MembraneParameterErrorsNameTheKeyAtItsFileAndLine) {
  // issue 16 item 10: these reached the user as "[membrane]: layers = 2: ..." without a line
  const std::string bonded = read(std::string(TX_SOURCE_DIR) + "/sample_data/bonded/tiny_bonded.toml");
  std::string rings = bonded;
  rings.replace(rings.find("rings = 0"), 9, "rings = 2");
  const std::string file = (fs::temp_directory_path() / ("rings_" + std::to_string(::getpid()) + ".toml")).string();
  const std::string e1 = run_error(rings, "rings");
  EXPECT_THAT(e1, StartsWith(file + ":" + std::to_string(line_of(rings, "rings = 2")) +
                             ": membrane.rings = 2: need at least 3 rings"));
  EXPECT_THAT(e1, HasSubstr("(lateral.model = bonded)"));
  EXPECT_THAT(e1, ::testing::Not(HasSubstr("layers")));
  // a value the schema allows and the bonded lattice does not (hexagonal: nu <= 1/3)
  std::string nu = bonded;
  nu.replace(nu.find("poisson_ratio = 0.3\nthickness"), 19, "poisson_ratio = 0.45");
  const std::string e2 = run_error(nu, "nu");
  const std::string file2 = (fs::temp_directory_path() / ("nu_" + std::to_string(::getpid()) + ".toml")).string();
  EXPECT_THAT(e2, StartsWith(file2 + ":" + std::to_string(line_of(nu, "poisson_ratio = 0.45")) +
                             ": membrane.poisson_ratio = 0.45: must be in (-1, 1/3]"));
  // given by --set: named as such
  EXPECT_THAT(run_error(bonded, "set", {"membrane.rings=2"}),
              StartsWith("--set: membrane.rings = 2: need at least 3 rings"));
  // the faceted membrane: layers = 0 without nodes_per_layer
  std::string faceted = read(std::string(TX_SOURCE_DIR) + "/sample_data/faceted/tiny_faceted.toml");
  faceted.replace(faceted.find("layers = 6"), 10, "layers = 0");
  const std::string file3 = (fs::temp_directory_path() / ("layers_" + std::to_string(::getpid()) + ".toml")).string();
  EXPECT_THAT(run_error(faceted, "layers"), StartsWith(file3 + ":" + std::to_string(line_of(faceted, "layers = 0")) +
                                                       ": membrane.layers = 0: must be >= 1"));
}

}  // namespace
