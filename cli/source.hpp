#pragma once
/// \file Opening "a run" from the command line: a triaxkit HDF5 run, or foreign output
/// (LIGGGHTS/LAMMPS dumps, YADE exports, generic CSV) through the reader registry.
#include <filesystem>
#include <memory>
#include <vector>

#include "cli/options.hpp"
#include "core/frame_source.hpp"
#include "readers/reader_options.hpp"

namespace tx::cli {

/// Adds --format, --units, --pairs, --walls, --timestep, --axis ... bound to `ro`.
void add_reader_options(po::options_description& opts, readers::ReaderOptions& ro);
/// True if `path` is a triaxkit HDF5 run file.
bool is_run_file(const std::filesystem::path& path);
/// An HDF5 run (if `paths` is one .h5 run file and no --format is given) or a reader.
std::unique_ptr<FrameSource> open_source(const std::vector<std::string>& paths, const readers::ReaderOptions& ro);

}  // namespace tx::cli
