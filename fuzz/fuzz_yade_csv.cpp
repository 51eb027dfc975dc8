// libFuzzer harness: the YADE tables of one frame (particles, contacts, wallcontacts, walls,
// membrane_nodes, membrane_links, membrane_pfacets, otherbodies; separated by "\n====\n") are
// written as plain CSV into a private temp directory with a fixed JSON, then read as a frame.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "fuzz_split.hpp"
#include "readers/yade_csv_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fs = std::filesystem;
  // /dev/shm when available: the harness writes up to 8 small files per input.
  static const fs::path dir = (fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path()) /
                              ("tx_fuzz_yade_" + std::to_string(getpid()));
  static const char* tables[] = {"particles",      "contacts",       "wallcontacts",     "walls",
                                 "membrane_nodes", "membrane_links", "membrane_pfacets", "otherbodies"};
  static bool init =
      [] {
        fs::create_directories(dir);
        std::ofstream(dir / "f_yade.json")
            << "{\"iter\": 10, \"time\": 0.5, \"dt\": 1e-6, \"periodic\": false, "
               "\"membrane\": {\"pressure\": 1e5}, \"platen_ids\": {\"bottom\": 0, \"top\": 1}}";
        return true;
      }();
  (void)init;
  std::vector<std::string_view> parts = tx::fuzz::split_parts(data, size, 8);
  for (std::size_t k = 0; k < 8; ++k) {
    fs::path p = dir / ("f_" + std::string(tables[k]) + ".csv");
    if (k < parts.size())
      std::ofstream(p, std::ios::binary | std::ios::trunc) << parts[k];
    else
      fs::remove(p);
  }
  try {
    tx::readers::YadeCsvSource src({dir}, {});
    while (src.next()) {}
  } catch (const tx::InputError&) {}
  return 0;
}
