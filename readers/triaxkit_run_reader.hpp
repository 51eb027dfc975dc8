#pragma once
/// \file The triaxkit HDF5 run (docs/run-format.md) as a format of the reader registry, beside
/// the foreign ones: sniffed by the HDF5 file signature, opened with core's RunReader (which
/// says "not a triaxkit run file" for other HDF5 files, and names a truncated or corrupt one).
#include <filesystem>
#include <memory>
#include <vector>

#include "core/frame_source.hpp"
#include "readers/reader_options.hpp"

namespace tx::readers {

/// True if `path` is a regular file that starts with the HDF5 signature.
bool is_hdf5_file(const std::filesystem::path& path);

/// Opens one run file (a finished run or a `.partial` one); InputError for more than one path.
std::unique_ptr<FrameSource> open_triaxkit_run(const std::vector<std::filesystem::path>& paths,
                                               const ReaderOptions& opts);

}  // namespace tx::readers
