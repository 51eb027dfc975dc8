// tx_clump_library: writes the clump template library of sample_data/clumps/ from the fixed
// recipes below (docs/clumps.md section 4) and prints each template's statistics.
//   usage: tx_clump_library <output.toml>
#include <cstdio>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "sim/clump/clump_library.hpp"

namespace {
using namespace tx::sim::clump;

struct Named {
  const char* name;
  ShapeRecipe recipe;
};

// sand: 10-40 members, the largest inscribed spheres down to 0.22 of the first;
// ballast: about 100 members, down to 0.15 (finer corners), on a finer grid
const std::vector<Named> kRecipes = {
    {"sand_01", {1.15, 1.10, 16, 0.22, 40, 40, 101}},     {"sand_02", {1.30, 1.15, 20, 0.22, 40, 40, 102}},
    {"sand_03", {1.45, 1.20, 24, 0.22, 40, 40, 103}},     {"sand_04", {1.25, 1.40, 18, 0.22, 40, 40, 104}},
    {"sand_05", {1.60, 1.10, 22, 0.22, 40, 40, 105}},     {"sand_06", {1.10, 1.50, 26, 0.22, 40, 40, 106}},
    {"sand_07", {1.35, 1.30, 30, 0.22, 40, 40, 107}},     {"sand_08", {1.20, 1.25, 14, 0.22, 40, 40, 108}},
    {"ballast_01", {1.40, 1.30, 24, 0.12, 100, 60, 201}}, {"ballast_02", {1.60, 1.50, 20, 0.12, 100, 60, 202}},
    {"ballast_03", {1.25, 1.60, 28, 0.12, 100, 60, 203}},
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: tx_clump_library <output.toml>\n");
    return 2;
  }
  try {
    std::vector<LibraryEntry> lib;
    std::printf("%-11s %7s %8s %9s %9s %10s %9s\n", "name", "members", "L/I", "I/S", "convexity", "sphericity",
                "quad.err");
    for (const Named& n : kRecipes) {
      const GeneratedShape g = generate_shape(n.name, n.recipe);
      lib.push_back({g.shape, true, true, g.recipe, g.stats});
      std::printf("%-11s %7d %8.3f %9.3f %9.3f %10.3f %9.1e\n", n.name, g.stats.members, g.stats.elongation,
                  g.stats.flakiness, g.stats.convexity, g.stats.hull_sphericity, g.stats.quadrature_error);
    }
    const std::string tmp = std::string(argv[1]) + ".tmp";
    {
      std::ofstream out(tmp);
      if (!out) throw tx::InputError(argv[1], "cannot write");
      write_clump_library(
          out, lib,
          "# triaxkit clump template library: written by tx_clump_library (sim/clump/make_library.cpp);\n"
          "# recipe and format in docs/clumps.md. Lengths in units of the volume-equivalent diameter.\n");
      if (!out.flush()) throw tx::InputError(argv[1], "write failed");
    }
    if (std::rename(tmp.c_str(), argv[1]) != 0) throw tx::InputError(argv[1], "cannot rename " + tmp);
  } catch (const tx::InputError& e) {
    std::fprintf(stderr, "tx_clump_library: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tx_clump_library: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
