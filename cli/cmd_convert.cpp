// triaxkit convert: foreign DEM output -> HDF5 run (streamed, one frame in memory).
//
// Sample runs:
//   triaxkit convert dumps/atoms.lammpstrj --pairs dumps/contacts.local -o pack.h5
//   triaxkit convert ../shared/reference/yade/data/walls_linear_N3000 -o walls.h5
#include <iostream>

#include "cli/options.hpp"
#include "cli/source.hpp"
#include "cli/xdmf.hpp"
#include "core/error.hpp"
#include "core/output_path.hpp"
#include "readers/registry.hpp"

namespace tx::cli {

int cmd_convert(const Args& args) {
  po::options_description opts("convert options");
  std::vector<std::string> inputs;
  std::string out;
  readers::ReaderOptions ro;
  opts.add_options()("input", po::value(&inputs)->multitoken(), "dump file(s) or export folder")(
      "out,o", po::value(&out)->required(), "output run file (.h5)")("overwrite", "replace an existing run file")(
      "no-xdmf", "do not write the ParaView .xdmf");
  add_reader_options(opts, ro);
  po::positional_options_description pos;
  pos.add("input", -1);
  po::variables_map vm;
  if (!parse_options("convert", args, opts, pos, vm, "<dump or folder>... -o run.h5 [--format F] [--pairs F...]",
                     "  triaxkit convert atoms.lammpstrj --pairs contacts.local -o pack.h5\n"
                     "  triaxkit convert ../shared/reference/yade/data/walls_linear_N3000 -o walls.h5\n"))
    return 0;
  if (inputs.empty()) throw InputError("", "triaxkit convert: no input given (see --help)");
  std::vector<std::filesystem::path> p(inputs.begin(), inputs.end());
  // Before reading anything: the output (and the .xdmf beside it) never replaces an input.
  std::vector<std::filesystem::path> read = p;
  read.insert(read.end(), ro.pair_files.begin(), ro.pair_files.end());
  read.insert(read.end(), ro.wall_files.begin(), ro.wall_files.end());
  check_output_file(out, "-o");
  check_not_an_input(out, read, "-o");
  if (!vm.count("no-xdmf")) check_not_an_input(std::filesystem::path(out).replace_extension(".xdmf"), read, "-o (its .xdmf)");
  if (std::filesystem::exists(out) && !vm.count("overwrite"))
    throw InputError(out, "output exists; choose another name or allow overwriting (--overwrite)");
  auto src = readers::open(p, ro);
  RunWriterOptions wo;
  wo.overwrite = vm.count("overwrite") > 0;
  const std::size_t n = readers::convert(*src, out, wo);
  if (!vm.count("no-xdmf")) write_xdmf(out);
  std::cerr << out << ": " << n << " frames converted\n";
  std::cout << out << "\n";
  return 0;
}

}  // namespace tx::cli
