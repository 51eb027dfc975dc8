// libFuzzer harness: an atom dump, a pair local dump and a wall local dump (parts separated by
// "\n====\n") through the full LAMMPS/LIGGGHTS frame source. Any exception other than
// tx::InputError, any crash or sanitizer report is a finding.
#include <cstdint>

#include "core/error.hpp"
#include "fuzz_split.hpp"
#include "readers/lammps_dump_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tx;
  using namespace tx::readers;
  std::vector<std::string_view> parts = tx::fuzz::split_parts(data, size, 3);
  auto reader = [&](std::size_t k) -> std::unique_ptr<DumpReader> {
    if (k >= parts.size()) return nullptr;
    return std::make_unique<DumpReader>(
        std::make_unique<LineReader>(memory_bytes(parts[k]), "part" + std::to_string(k)));
  };
  for (DumpFlavor flavor : {DumpFlavor::liggghts, DumpFlavor::lammps}) {
    try {
      ReaderOptions o;
      o.wall_columns = "wx wy wz x2 y2 z2 mesh facet id fx fy fz fnx fny fnz ftx fty ftz - - - area delta cpx cpy cpz";
      o.pair_columns = flavor == DumpFlavor::lammps ? "" : kLiggghtsPairColumns;
      if (flavor == DumpFlavor::lammps) o.axial_axis = "y";
      LammpsDumpSource src(reader(0), reader(1), reader(2), o, flavor);
      int n = 0;
      while (src.next() && ++n < 64) {}
    } catch (const tx::InputError&) {}
  }
  return 0;
}
