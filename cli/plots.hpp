#pragma once
/// \file The figure set of an analysed run: analogues of the paper's Figs. 8-18.
#include <filesystem>
#include <string>
#include <vector>

#include "core/run.hpp"
#include "core/table.hpp"

namespace tx::cli {

/// One analysed run: its name, metadata and analysis table (corrections/analysis.hpp columns).
struct AnalysedRun {
  std::string name;
  RunMeta meta;
  Table table;
};

struct PlotResult {
  std::vector<std::filesystem::path> figures;  ///< PNGs written
  std::vector<std::string> skipped;            ///< "figure: why" for figures with no data
};

/// Writes every figure that the runs have data for into `dir` (PNG, SVG, CSV, .gp each).
/// With several runs, the comparison figures overlay them (e.g. faceted vs bonded membrane).
PlotResult make_figures(const std::vector<AnalysedRun>& runs, const std::filesystem::path& dir);

/// Loads a run's analysis: `/analysis/decomposition` of an HDF5 run (analysing it first if
/// absent), or an analysis CSV written by `triaxkit analyze`.
AnalysedRun load_analysed_run(const std::filesystem::path& path);

}  // namespace tx::cli
