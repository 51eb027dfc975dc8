#pragma once
/// \file The figure set of an analysed run: analogues of the paper's Figs. 8-18.
#include <filesystem>
#include <string>
#include <vector>

#include "cli/source.hpp"
#include "core/run.hpp"
#include "core/table.hpp"
#include "lab/eq7_fit.hpp"

namespace tx::cli {

/// One analysed run: its name, metadata and analysis table (corrections/analysis.hpp columns).
struct AnalysedRun {
  std::string name;
  std::string source;  ///< the file it was loaded from (error locations)
  RunMeta meta;
  Table table;
};

struct PlotResult {
  std::vector<std::filesystem::path> figures;  ///< PNGs written
  std::vector<std::string> skipped;            ///< "figure: why" for figures with no data
};

/// Rows of the shear stage (strains are referenced to its first frame); every row of a
/// table without stages or without shear frames (foreign dumps).
std::vector<bool> shear_rows(const Table& table);
/// Shear rows whose eps_a is finite, >= 0 and strictly increasing: a monotonic strain path
/// for interpolation on eps_a (correction tables, lab comparison, study curves).
std::vector<std::size_t> shear_path_rows(const Table& table);
/// The Eq. 7 inputs of an analysed run (shear frames only); throws InputError naming the run
/// if a column is missing or group (5) is absent.
corrections::Eq7Data eq7_data(const AnalysedRun& run);

/// "<name>: volume <source>; height <source>; p <value and source>" from the table's source
/// columns (empty for tables written before issue 15).
std::string sample_line(const AnalysedRun& run);

/// Writes every figure that the runs have data for into `dir` (PNG, SVG, CSV, .gp each).
/// With several runs, the comparison figures overlay them (e.g. faceted vs bonded membrane).
PlotResult make_figures(const std::vector<AnalysedRun>& runs, const std::filesystem::path& dir);

/// Loads a run's analysis: an analysis CSV written by `triaxkit analyze`; `/analysis/decomposition`
/// of an HDF5 run (analysing it first if absent, or again when `options` say something about
/// the sample: options.sample_given()); or any other run source (dumps, a YADE export) opened
/// and analysed with `options`.
AnalysedRun load_analysed_run(const std::filesystem::path& path, const RunSourceOptions& options = {});

}  // namespace tx::cli
