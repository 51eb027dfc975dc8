#pragma once
/// \file Opening "a run" from the command line through the reader registry (a triaxkit HDF5
/// run, LIGGGHTS/LAMMPS dumps, YADE exports, generic CSV: readers/registry.hpp), with what
/// the user says about its sample (issue 15): geometry (--radius, --diameter, --volume,
/// --height, --mesh, --volume-from hull, --platens) and the confining pressure. Every command
/// that opens a run (analyze, convert, plot, fit, compare) takes these options from here.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/options.hpp"
#include "core/frame_source.hpp"
#include "core/table.hpp"
#include "corrections/analysis.hpp"
#include "readers/reader_options.hpp"

namespace tx::cli {

/// The run-source options as typed (quantities keep their units until parsed).
struct RunSourceOptions {
  readers::ReaderOptions reader;
  std::string radius, diameter, volume, height, confining_pressure;
  std::string volume_from = "source";  ///< "source" or "hull"
  std::vector<std::string> mesh;
  /// True if any option about the sample or its pressure was given (then a stored analysis
  /// of an HDF5 run is not reused: the run is analysed again with them).
  bool sample_given() const;
};

/// Adds --format, --units, --pairs, --walls, --timestep, --axis ... bound to `ro`.
void add_reader_options(po::options_description& opts, readers::ReaderOptions& ro);
/// Adds the reader options and the sample options (--radius, --diameter, --volume, --height,
/// --mesh, --volume-from, --platens, --platen-columns, --confining-pressure). With
/// `lab_clashes` (commands that also describe a lab sample: compare) the run's --diameter,
/// --height and --volume are named --run-diameter, --run-height and --run-volume.
void add_run_source_options(po::options_description& opts, RunSourceOptions& o, bool lab_clashes = false);
/// Every file the command reads: the inputs, --pairs, --walls, --mesh and --platens files (an
/// output must not be one of them).
std::vector<std::filesystem::path> input_files(const std::vector<std::string>& paths, const RunSourceOptions& o);
/// True if `path` is a triaxkit HDF5 run file.
bool is_run_file(const std::filesystem::path& path);
/// True if `path` is an analysis table written by `triaxkit analyze` (CSV, first column step [1]).
bool is_analysis_csv(const std::filesystem::path& path);
/// Where `triaxkit analyze` writes the table of `input` by default: `<stem>_analysis.csv`
/// beside it.
std::filesystem::path analysis_csv_beside(const std::filesystem::path& input);
/// The analysis table of the run file `run` (with `frame_count` complete frames) as analyze left
/// it: the CSV beside the run if it is not older than the run and has one row per frame, else
/// the table stored inside the run (analyze --store, and runs analysed before the table moved
/// beside the run), else nothing (the run is to be analysed).
std::optional<Table> stored_analysis(const std::filesystem::path& run, std::size_t frame_count);
/// The registry's reader of `paths` (--format, or the sniffed format of the first path).
std::unique_ptr<FrameSource> open_source(const std::vector<std::string>& paths, const readers::ReaderOptions& ro);
/// The same, with --confining-pressure applied to the run's metadata (a note on stderr when it
/// replaces the source's own p).
std::unique_ptr<FrameSource> open_source(const std::vector<std::string>& paths, const RunSourceOptions& o);
/// The user's sample geometry, parsed (InputError naming the option for a bad value or a
/// conflicting combination).
corrections::SampleGeometry sample_geometry(const RunSourceOptions& o);
/// Analysis options for a run opened with `o` (the sample geometry filled in).
corrections::AnalysisOptions analysis_options(const RunSourceOptions& o, const std::string& source_name);
/// The summary lines of an analysis: where V, H and p came from.
std::vector<std::string> source_summary(const corrections::AnalysisReport& rep);

}  // namespace tx::cli
