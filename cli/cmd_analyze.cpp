// triaxkit analyze: stress decomposition (paper Eqs. 2-6) of every frame of a run or of a
// foreign dump series, one row per frame, written as CSV and into the HDF5 run.
//
// Sample runs:
//   triaxkit analyze run.h5                          (-> run_analysis.csv and /analysis in run.h5)
//   triaxkit analyze atoms.lammpstrj --pairs contacts.local -o pack_analysis.csv
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <vector>

#include "cli/options.hpp"
#include "cli/source.hpp"
#include "core/error.hpp"
#include "core/output_path.hpp"
#include "corrections/analysis.hpp"

namespace tx::cli {

int cmd_analyze(const Args& args) {
  po::options_description opts("analyze options");
  std::vector<std::string> inputs;
  std::string out, reference = "first_shear";
  readers::ReaderOptions ro;
  opts.add_options()("input", po::value(&inputs)->multitoken(), "run file (.h5), or dump file(s) / export folder")(
      "out,o", po::value(&out), "CSV output (default: <input stem>_analysis.csv)")(
      "no-store", "do not write the table into the HDF5 run (/analysis/decomposition)")(
      "reference", po::value(&reference)->default_value("first_shear"),
      "strain reference: first_shear (first shear frame), first (first frame), meta (H0, D0 of the run)")(
      "contact-points", "left sides of Eqs. 4-5 at contact points (paper's literal form) instead of grain centres")(
      "no-self-intersection-check", "skip the CGAL self-intersection check of the membrane surface");
  add_reader_options(opts, ro);
  po::positional_options_description pos;
  pos.add("input", -1);
  po::variables_map vm;
  if (!parse_options("analyze", args, opts, pos, vm, "<run.h5 | dumps...> [-o table.csv]",
                     "  triaxkit analyze run.h5\n"
                     "  triaxkit analyze atoms.lammpstrj --pairs contacts.local -o pack_analysis.csv\n"))
    return 0;
  if (inputs.empty()) throw InputError("", "triaxkit analyze: no input given (see --help)");
  corrections::AnalysisOptions ao;
  if (reference == "first_shear")
    ao.strain_reference = corrections::StrainReference::first_shear_frame;
  else if (reference == "first")
    ao.strain_reference = corrections::StrainReference::first_frame;
  else if (reference == "meta")
    ao.strain_reference = corrections::StrainReference::run_meta;
  else
    throw InputError("--reference", "'" + reference + "': expected first_shear, first or meta");
  ao.decomposition.boundary_at_contact_points = vm.count("contact-points") > 0;
  ao.geometry.check_self_intersection = vm.count("no-self-intersection-check") == 0;
  ao.source_name = inputs.front();
  if (out.empty()) {
    std::filesystem::path p(inputs.front());
    out = (p.parent_path() / (p.stem().string() + "_analysis.csv")).string();
  }
  // The output is checked before the (possibly long) analysis, and never replaces an input.
  check_output_file(out, "-o");
  std::vector<std::filesystem::path> read(inputs.begin(), inputs.end());
  read.insert(read.end(), ro.pair_files.begin(), ro.pair_files.end());
  read.insert(read.end(), ro.wall_files.begin(), ro.wall_files.end());
  check_not_an_input(out, read, "-o");
  const bool store = !vm.count("no-store") && inputs.size() == 1 && ro.format.empty() && is_run_file(inputs.front());
  if (store && ::access(inputs.front().c_str(), W_OK) != 0)
    throw InputError(inputs.front(), std::string("cannot store the analysis into the run: ") + std::strerror(errno) +
                                         " (a read-only file); give --no-store to write the CSV only");
  auto src = open_source(inputs, ro);
  const corrections::AnalysisReport rep = corrections::analyze_run_report(*src, ao);
  src.reset();  // HDF5 will not reopen the run for writing while it is open for reading
  corrections::write_analysis(rep.table, out, store ? std::filesystem::path(inputs.front()) : std::filesystem::path());
  std::cerr << out << ": " << rep.table.rows() << " frames, " << rep.table.columns().size() << " columns"
            << (store ? " (also stored in " + inputs.front() + ":/analysis/decomposition)" : "") << "\n";
  for (const auto& n : rep.notes) std::cerr << "note: " << n << "\n";
  // Closure residuals: the first measure of a run's error.
  // eqN_static: static equilibrium (resultants taken as zero); eqN: with the measured
  // resultants, which closes to round-off when the bookkeeping of the forces is right.
  // A run with a shear stage is summarised over its shear frames: generation and the
  // consolidation ramp are not in equilibrium and would swamp the figure.
  const Column* stage = rep.table.find("stage");
  std::vector<bool> use(rep.table.rows(), true);
  std::string over = "frames";
  if (stage && std::count(stage->values.begin(), stage->values.end(), static_cast<double>(static_cast<int>(Stage::shear)))) {
    for (std::size_t k = 0; k < use.size(); ++k) use[k] = stage->values[k] == static_cast<double>(static_cast<int>(Stage::shear));
    over = "shear frames";
  }
  for (const char* eq : {"eq4_static", "eq5_static", "eq6_static", "eq4", "eq5", "eq6"}) {
    const Column* c = rep.table.find(std::string(eq) + "_res_frac");
    if (!c) continue;
    double worst = NAN, sum = 0;
    int n = 0;
    for (std::size_t k = 0; k < c->values.size(); ++k)
      if (const double v = c->values[k]; use[k] && !std::isnan(v)) {
        worst = std::isnan(worst) ? std::abs(v) : std::max(worst, std::abs(v));
        sum += std::abs(v);
        ++n;
      }
    if (n)
      std::fprintf(stderr, "%s closure residual: mean %.3g %%, max %.3g %% of p over %d %s\n", eq, 100 * sum / n,
                   100 * worst, n, over.c_str());
    else
      std::fprintf(stderr, "%s closure residual: not computable (a term is absent in every frame)\n", eq);
  }
  std::cout << out << "\n";
  return 0;
}

}  // namespace tx::cli
