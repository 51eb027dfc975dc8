#pragma once
/// \file The figure set of an analysed run: analogues of the paper's Figs. 8-18.
#include <filesystem>
#include <string>
#include <vector>

#include "core/run.hpp"
#include "core/table.hpp"
#include "corrections/eq7_fit.hpp"
#include "readers/reader_options.hpp"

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

/// Rows of the shear stage (strains are referenced to its first frame); every row of a
/// table without stages or without shear frames (foreign dumps).
std::vector<bool> shear_rows(const Table& table);
/// Shear rows whose eps_a is finite, >= 0 and strictly increasing: a monotonic strain path
/// for interpolation on eps_a (correction tables, lab comparison, study curves).
std::vector<std::size_t> shear_path_rows(const Table& table);
/// The Eq. 7 inputs of an analysed run (shear frames only); throws InputError naming the run
/// if a column is missing or group (5) is absent.
corrections::Eq7Data eq7_data(const AnalysedRun& run);

/// Writes every figure that the runs have data for into `dir` (PNG, SVG, CSV, .gp each).
/// With several runs, the comparison figures overlay them (e.g. faceted vs bonded membrane).
PlotResult make_figures(const std::vector<AnalysedRun>& runs, const std::filesystem::path& dir);

/// Loads a run's analysis: `/analysis/decomposition` of an HDF5 run (analysing it first if
/// absent), or an analysis CSV written by `triaxkit analyze`.
AnalysedRun load_analysed_run(const std::filesystem::path& path);
/// The runs of a command taking several: each input an HDF5 run or an analysis CSV (a table
/// with an eps_a column); otherwise (or with --format) all the inputs together are one run
/// of another code (dumps, with the reader options' --pairs ...), analysed here.
std::vector<AnalysedRun> load_analysed_runs(const std::vector<std::string>& inputs, const readers::ReaderOptions& ro);

}  // namespace tx::cli
