// triaxkit plot: the figures of one or more analysed runs (PNG + SVG, data as CSV beside).
//
// Sample runs:
//   triaxkit plot run.h5 -o figures/
//   triaxkit plot faceted.h5 bonded.h5 -o compare/      (membrane models compared)
//   triaxkit plot atoms.liggghts --pairs pairs.local --walls walls.local --radius 5.5mm --confining-pressure 60kPa
#include <iostream>

#include "cli/options.hpp"
#include "cli/plots.hpp"
#include "core/error.hpp"

namespace tx::cli {

int cmd_plot(const Args& args) {
  po::options_description opts("plot options");
  std::vector<std::string> inputs;
  std::string out = "figures";
  RunSourceOptions so;
  opts.add_options()("input", po::value(&inputs)->multitoken(),
                     "runs: .h5 files, analysis CSVs, or foreign runs (a dump with --pairs/--walls, a YADE folder)")(
      "out,o", po::value(&out)->default_value("figures"), "output folder");
  add_run_source_options(opts, so);
  po::positional_options_description pos;
  pos.add("input", -1);
  po::variables_map vm;
  if (!parse_options("plot", args, opts, pos, vm, "<run.h5 | analysis.csv>... [-o folder]",
                     "  triaxkit plot run.h5 -o figures/\n  triaxkit plot faceted.h5 bonded.h5 -o compare/\n"
                     "  triaxkit plot ../shared/reference/yade/data/membrane_linear_N1000 -o yade_figures/\n"
                     "  triaxkit plot atoms.liggghts --pairs pairs.local --walls walls.local --radius 5.5mm \\\n"
                     "                --confining-pressure 60kPa -o cell_figures/\n"))
    return 0;
  if (inputs.empty()) throw InputError("", "triaxkit plot: no input given (see --help)");
  std::vector<AnalysedRun> runs;
  for (const auto& i : inputs) {
    runs.push_back(load_analysed_run(i, so));
    if (const std::string l = sample_line(runs.back()); !l.empty()) std::cerr << l << "\n";
  }
  const PlotResult r = make_figures(runs, out);
  for (const auto& s : r.skipped) std::cerr << "skipped " << s << "\n";
  for (const auto& p : r.figures) std::cout << p.string() << "\n";
  return 0;
}

}  // namespace tx::cli
