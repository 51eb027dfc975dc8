// triaxkit plot: the figures of one or more analysed runs (PNG + SVG, data as CSV beside).
//
// Sample runs:
//   triaxkit plot run.h5 -o figures/
//   triaxkit plot faceted.h5 bonded.h5 -o compare/      (membrane models compared)
#include <iostream>

#include "cli/options.hpp"
#include "cli/plots.hpp"
#include "core/error.hpp"
#include "core/output_path.hpp"

namespace tx::cli {

int cmd_plot(const Args& args) {
  po::options_description opts("plot options");
  std::vector<std::string> inputs;
  std::string out = "figures";
  opts.add_options()("input", po::value(&inputs)->multitoken(), "run files (.h5) or analysis CSVs")(
      "out,o", po::value(&out)->default_value("figures"), "output folder");
  po::positional_options_description pos;
  pos.add("input", -1);
  po::variables_map vm;
  if (!parse_options("plot", args, opts, pos, vm, "<run.h5 | analysis.csv>... [-o folder]",
                     "  triaxkit plot run.h5 -o figures/\n  triaxkit plot faceted.h5 bonded.h5 -o compare/\n"))
    return 0;
  if (inputs.empty()) throw InputError("", "triaxkit plot: no input given (see --help)");
  check_output_dir(out, "-o");
  std::vector<AnalysedRun> runs;
  for (const auto& i : inputs) runs.push_back(load_analysed_run(i));
  const PlotResult r = make_figures(runs, out);
  for (const auto& s : r.skipped) std::cerr << "skipped " << s << "\n";
  for (const auto& p : r.figures) std::cout << p.string() << "\n";
  return 0;
}

}  // namespace tx::cli
