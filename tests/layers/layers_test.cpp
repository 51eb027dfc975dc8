// The layering of the libraries and of the simulator's models, checked on the sources: every
// quoted #include of a file must be in the allowed list of the file's layer. Models (contact
// laws, lateral boundaries) see only core and the simulator's seams, never the driver; the
// libraries beside each other (readers, corrections, lab, sim) do not see each other; cli is on
// top. Text reading (the line reader and tokenizer) is in core, shared by readers and lab.
// A new folder or file outside the table fails the test: add it to kLayers with what it may use.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

namespace {
namespace fs = std::filesystem;

struct Layer {
  std::string name;
  std::vector<std::string> members;  ///< path prefixes of its files ("sim/faceted/", "sim/rigid_cylinder.")
  std::vector<std::string> allowed;  ///< include prefixes it may use
};

const std::vector<std::string> kSeams = {"sim/errors.hpp", "sim/lateral_boundary.hpp", "sim/membrane_factory.hpp"};

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

const std::vector<Layer> kLayers = {
    {"core", {"core/"}, {"core/"}},
    {"readers", {"readers/"}, {"core/", "readers/"}},
    {"corrections", {"corrections/"}, {"core/", "corrections/"}},
    // the lab corrections: formulas, Eq. 7 fit, lab data readers, lab-vs-DEM comparison
    {"lab", {"lab/"}, {"core/", "lab/"}},
    // the simulator's models: contact laws, the rigid cylinder, the two membranes
    {"sim contact laws", {"sim/contact/"}, {"core/", "sim/contact/", "sim/errors.hpp"}},
    {"sim rigid cylinder", {"sim/rigid_cylinder."}, with({"core/", "sim/contact/", "sim/rigid_cylinder.hpp"}, kSeams)},
    {"sim faceted membrane", {"sim/faceted/"}, with({"core/", "sim/contact/", "sim/faceted/"}, kSeams)},
    {"sim bonded membrane", {"sim/bonded/"}, with({"core/", "sim/contact/", "sim/bonded/"}, kSeams)},
    // clumps (issue 18): mass properties, rigid bodies, shape templates; coupled to the driver later
    {"sim clumps", {"sim/clump/"}, with({"core/", "sim/contact/", "sim/clump/"}, kSeams)},
    // the seams the models plug into
    {"sim seams", kSeams, with({"core/", "sim/contact/"}, kSeams)},
    // the driver, its stages and the rest of the simulator's core (grain system, scene, registry)
    {"sim driver",
     {"sim/driver/", "sim/driver.", "sim/dem_system.", "sim/dem_system_", "sim/scene.", "sim/scene_estimate.",
      "sim/run_estimate.", "sim/lateral_boundaries."},
     {"core/", "sim/"}},
    // writers of other codes' inputs (LAMMPS): read a scene and a run's state, never the driver's stages
    {"exporters", {"exporters/"}, {"core/", "sim/", "exporters/"}},
    {"cli", {"cli/"}, {"core/", "readers/", "corrections/", "lab/", "sim/", "exporters/", "cli/"}},
};

/// The layer of a source path (longest member prefix), or nullptr.
const Layer* layer_of(const std::string& path) {
  const Layer* best = nullptr;
  std::size_t len = 0;
  for (const Layer& l : kLayers)
    for (const std::string& m : l.members)
      if (path.rfind(m, 0) == 0 && m.size() > len) {
        best = &l;
        len = m.size();
      }
  return best;
}

/// Empty if `file` may include `target`, else the reason.
std::string check_include(const std::string& file, const std::string& target) {
  const Layer* l = layer_of(file);
  if (!l) return file + ": not in any layer (add it to kLayers in tests/layers/layers_test.cpp)";
  for (const std::string& a : l->allowed)
    if (target.rfind(a, 0) == 0) return "";
  return file + " (" + l->name + ") includes " + target;
}

struct Include {
  std::string file, target;
};

std::vector<Include> project_includes() {
  const fs::path root(TX_SOURCE_DIR);
  const std::regex inc(R"re(^\s*#\s*include\s*"([^"]+)")re");
  std::vector<Include> out;
  for (const char* dir : {"core", "readers", "corrections", "lab", "sim", "exporters", "cli"}) {
    for (const auto& e : fs::recursive_directory_iterator(root / dir)) {
      const std::string ext = e.path().extension().string();
      if (ext != ".cpp" && ext != ".hpp") continue;
      const std::string rel = fs::relative(e.path(), root).generic_string();
      std::ifstream in(e.path());
      std::smatch m;
      bool any = false;
      for (std::string line; std::getline(in, line);)
        if (std::regex_search(line, m, inc)) {
          out.push_back({rel, m[1]});
          any = true;
        }
      if (!any) out.push_back({rel, ""});  // still has to be in a layer
    }
  }
  return out;
}

TEST(Layers, EveryIncludeIsAllowedByItsLayer) {
  const std::vector<Include> includes = project_includes();
  ASSERT_GT(includes.size(), 200u);  // the sources were found
  std::vector<std::string> bad;
  for (const Include& i : includes) {
    if (!layer_of(i.file)) {
      bad.push_back(check_include(i.file, i.target));
      continue;
    }
    // a file may include a header of its own folder by its full path only
    if (i.target.empty() || i.target.find('/') == std::string::npos) continue;
    const std::string why = check_include(i.file, i.target);
    if (!why.empty()) bad.push_back(why);
  }
  EXPECT_THAT(bad, ::testing::IsEmpty());
}

TEST(Layers, NoModelSeesTheDriver) {
  // the arrow issue 17 removed: the bonded membrane included sim/driver.hpp for an exception
  for (const std::string model :
       {"sim/bonded/membrane_bonded.hpp", "sim/faceted/membrane_faceted.cpp", "sim/rigid_cylinder.cpp",
        "sim/contact/hertz_mindlin.hpp", "sim/lateral_boundary.hpp"}) {
    for (const std::string driver :
         {"sim/driver.hpp", "sim/driver/simulation.hpp", "sim/scene.hpp", "sim/dem_system.hpp"})
      EXPECT_THAT(check_include(model, driver), ::testing::HasSubstr("includes " + driver)) << model;
    EXPECT_EQ(check_include(model, "sim/errors.hpp"), "") << model;
  }
  // and the libraries beside each other
  EXPECT_THAT(check_include("readers/lammps_dump.cpp", "sim/driver.hpp"), ::testing::HasSubstr("(readers) includes"));
  EXPECT_THAT(check_include("core/run.cpp", "readers/reader.hpp"), ::testing::HasSubstr("(core) includes"));
  // the lab corrections beside the decomposition and the readers (issue 17): core below, cli above
  EXPECT_THAT(check_include("lab/lab_dem.cpp", "corrections/analysis.hpp"), ::testing::HasSubstr("(lab) includes"));
  EXPECT_THAT(check_include("lab/lab_data.cpp", "readers/csv_table.hpp"), ::testing::HasSubstr("(lab) includes"));
  EXPECT_THAT(check_include("corrections/analysis.cpp", "lab/formulas.hpp"),
              ::testing::HasSubstr("(corrections) includes"));
  EXPECT_EQ(check_include("lab/lab_data.cpp", "core/line_reader.hpp"), "");
  EXPECT_EQ(check_include("readers/csv_table.cpp", "core/line_reader.hpp"), "");
  EXPECT_EQ(check_include("cli/cmd_lab.cpp", "lab/lab_dem.hpp"), "");
  EXPECT_EQ(check_include("sim/driver/shear.cpp", "sim/driver/simulation.hpp"), "");
  EXPECT_THAT(check_include("tools/x.cpp", "core/run.hpp"), ::testing::HasSubstr("not in any layer"));
}

}  // namespace
