// triaxkit: DEM triaxial tests and membrane corrections.
//
// Sample runs:
//   triaxkit demo --out out/demo
//   triaxkit simulate sample_data/scenes/default_sand.toml -o run.h5
//   triaxkit analyze run.h5 -o run_analysis.csv
//   triaxkit inspect run.h5
//   triaxkit export lammps sample_data/scenes/tiny_rigid.toml -o tiny_lmp
//
// Exit codes: 0 ok, 2 bad input (one line on stderr), 1 internal error.
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string_view>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "core/error.hpp"

namespace {

struct Command {
  std::string_view name;
  int (*run)(const tx::cli::Args&);
  std::string_view summary;
};

constexpr Command kCommands[] = {
    {"demo", tx::cli::cmd_demo, "run the bundled default scene, analyse it, write figures and tables"},
    {"simulate", tx::cli::cmd_simulate, "run a DEM triaxial test from a scene file into an HDF5 run"},
    {"analyze", tx::cli::cmd_analyze, "stress decomposition (paper Eqs. 2-6) of a run or foreign dump"},
    {"fit", tx::cli::cmd_fit, "fit the coefficient k of Eq. 7 over one or more runs"},
    {"table", tx::cli::cmd_table, "membrane correction table for a membrane, sample and strain path"},
    {"correct", tx::cli::cmd_correct, "apply membrane and area corrections to a lab test"},
    {"compare", tx::cli::cmd_compare, "compare lab curves with DEM runs (RMSE, peak, critical state)"},
    {"convert", tx::cli::cmd_convert, "convert LIGGGHTS/LAMMPS/YADE output into the HDF5 run format"},
    {"inspect", tx::cli::cmd_inspect, "summary of a run: frames, force groups present, warnings"},
    {"plot", tx::cli::cmd_plot, "figures (PNG + SVG, data as CSV) of an analysed run"},
    {"xdmf", tx::cli::cmd_xdmf, "write the ParaView XDMF file beside a run"},
    {"study", tx::cli::cmd_study, "error against run time over settings of a scene"},
    {"calibrate", tx::cli::cmd_calibrate, "fit scene keys (e.g. friction) to a lab test's phi"},
    {"export", tx::cli::cmd_export, "write a scene or a run's state as a LAMMPS input folder"},
};

void print_usage(std::ostream& out) {
  out << "usage: triaxkit <command> [options]   (triaxkit <command> --help for details)\n\ncommands:\n";
  for (const auto& c : kCommands) out << "  " << c.name << std::string(11 - c.name.size(), ' ') << c.summary << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {  // one line, as every error (the list is one --help away)
    std::cerr << "error: no command given (run 'triaxkit --help' for the list)\n";
    return 2;
  }
  if (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    print_usage(std::cout);
    return 0;
  }
  const std::string_view name = argv[1];
  for (const auto& c : kCommands) {
    if (c.name != name) continue;
    const tx::cli::Args args(argv + 2, argv + argc);
    try {
      return c.run(args);
    } catch (const tx::InputError& e) {
      std::cerr << "error: " << tx::cli::one_line(e.what()) << "\n";
      return 2;
    } catch (const std::filesystem::filesystem_error& e) {
      // A path the user gave that cannot be created, read or replaced: bad input, path first.
      std::cerr << "error: " << e.path1().string() << ": " << tx::cli::one_line(e.code().message()) << " ("
                << tx::cli::one_line(e.what()) << ")\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "internal error: " << tx::cli::one_line(e.what()) << " (please report this)\n";
      return 1;
    }
  }
  std::cerr << "error: unknown command '" << name << "' (run 'triaxkit --help' for the list)\n";
  return 2;
}
