#pragma once
/// \file The reader registry: `open(paths, {format=...})` or sniffing of the first file's
/// header (the triaxkit HDF5 run is one of the formats: triaxkit_run), and `convert` of any
/// frame source into the HDF5 run format (through its FrameSink, core/frame_sink.hpp).
///
/// Sample use:
/// ```
/// tx::readers::ReaderOptions o;
/// o.pair_files = {"dumps/pairs.local"};
/// o.wall_files = {"dumps/walls.local"};
/// auto src = tx::readers::open({"dumps/atoms.liggghts"}, o);   // sniffed: liggghts_dump
/// while (auto f = src->next()) analyse(*f);                    // streamed, one frame in memory
/// tx::readers::convert(*tx::readers::open({"dumps/atoms.liggghts"}, o), "cell.h5");
/// ```
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/frame_source.hpp"
#include "core/run_io.hpp"
#include "readers/reader_options.hpp"

namespace tx::readers {

struct FormatInfo {
  std::string_view name;         ///< registry key, e.g. "lammps_dump"
  std::string_view description;  ///< one line for `--help` and error messages
};

/// Every registered format, in registry order.
std::vector<FormatInfo> known_formats();

/// The registry key whose sniffer accepts `path` (a file or a directory); throws InputError
/// naming the path and listing the known formats if none does.
std::string sniff_format(const std::filesystem::path& path);

/// Opens a frame source: `opts.format` if set (an unknown name throws, listing the known
/// formats), else the sniffed format of `paths.front()`.
std::unique_ptr<FrameSource> open(const std::vector<std::filesystem::path>& paths, const ReaderOptions& opts = {});

/// Streams every frame of `src` into a new HDF5 run at `out` (one frame in memory at a time);
/// returns the number of frames written. On a failure nothing is left (no `.partial`); a
/// `.partial` left by an interrupted conversion is replaced when `wopts.overwrite` is set.
std::size_t convert(FrameSource& src, const std::filesystem::path& out, const RunWriterOptions& wopts = {});

}  // namespace tx::readers
