#pragma once
/// \file A clump template library file (TOML, docs/clumps.md section 5):
///   format = "triaxkit-clumps", version = 1, length_unit = "d_eq"
///   [[template]]  name, volume (d_eq^3), inertia = [J1, J2, J3] (d_eq^5, principal moments per
///                 unit density, ascending), members = [[x, y, z, r], ...] (body frame: origin at
///                 the centre of mass, principal axes), optional [template.recipe] (the
///                 ShapeRecipe) and [template.stats] (the ShapeStats) tables.
/// Lengths are in units of the volume-equivalent diameter: a scene scales a template by the
/// d_eq it draws (ClumpTemplate::scaled). Reading checks every field and names file:line.
#include <iosfwd>
#include <string>
#include <vector>

#include "sim/clump/shape_generator.hpp"

namespace tx::sim::clump {

struct LibraryEntry {
  ClumpTemplate shape;
  bool has_recipe = false, has_stats = false;
  ShapeRecipe recipe;
  ShapeStats stats;
};

/// Writes the library (17 significant digits, so a read-back is exact).
void write_clump_library(std::ostream& out, const std::vector<LibraryEntry>& entries, const std::string& comment);
/// Reads a library; InputError("file:line", ...) for a syntax error, a missing, unknown or
/// out-of-range field (non-positive radius or volume, inertia not 3 positive ascending numbers).
std::vector<LibraryEntry> read_clump_library(const std::string& path);
std::vector<LibraryEntry> parse_clump_library(const std::string& text, const std::string& source);

}  // namespace tx::sim::clump
