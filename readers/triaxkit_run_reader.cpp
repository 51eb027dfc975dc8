#include "readers/triaxkit_run_reader.hpp"

#include <fstream>
#include <string>

#include "core/error.hpp"
#include "core/run_io.hpp"

namespace tx::readers {

bool is_hdf5_file(const std::filesystem::path& path) {
  if (std::filesystem::is_directory(path)) return false;
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  return in.gcount() == 8 && std::string(sig, 8) == "\x89HDF\r\n\x1a\n";
}

std::unique_ptr<FrameSource> open_triaxkit_run(const std::vector<std::filesystem::path>& paths, const ReaderOptions&) {
  if (paths.size() != 1)
    throw InputError(paths.at(1).string(), "a triaxkit run is read on its own (one .h5 file per source)");
  return std::make_unique<RunReader>(paths.front());
}

}  // namespace tx::readers
