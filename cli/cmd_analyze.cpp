// triaxkit analyze: stress decomposition (paper Eqs. 2-6) of every frame of a run or of a
// foreign dump series, one row per frame, written as CSV beside the input. The run file itself
// is never modified unless --store asks to keep the table inside it (/analysis/decomposition).
//
// Sample runs:
//   triaxkit analyze run.h5                          (-> run_analysis.csv; run.h5 untouched)
//   triaxkit analyze run.h5 --store                  (-> run_analysis.csv and /analysis in run.h5)
//   triaxkit analyze atoms.lammpstrj --pairs contacts.local -o pack_analysis.csv
//   triaxkit analyze atoms.liggghts --pairs pairs.local --walls walls.local --radius 5.5mm --confining-pressure 60kPa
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

namespace {

// Closure residuals: the first measure of a run's error.
// eqN_static: static equilibrium (resultants taken as zero); eqN: with the measured
// resultants, which closes to round-off when the bookkeeping of the forces is right.
// A run with a shear stage is summarised over its shear frames: generation and the
// consolidation ramp are not in equilibrium and would swamp the figure.
void print_closure_residuals(const Table& table) {
  const Column* stage = table.find("stage");
  std::vector<bool> use(table.rows(), true);
  std::string over = "frames";
  if (stage &&
      std::count(stage->values.begin(), stage->values.end(), static_cast<double>(static_cast<int>(Stage::shear)))) {
    for (std::size_t k = 0; k < use.size(); ++k)
      use[k] = stage->values[k] == static_cast<double>(static_cast<int>(Stage::shear));
    over = "shear frames";
  }
  for (const char* eq : {"eq4_static", "eq5_static", "eq6_static", "eq4", "eq5", "eq6"}) {
    const Column* c = table.find(std::string(eq) + "_res_frac");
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
}

}  // namespace

int cmd_analyze(const Args& args) {
  po::options_description opts("analyze options");
  std::vector<std::string> inputs;
  std::string out, reference = "first_shear", transfer = "auto";
  RunSourceOptions so;
  readers::ReaderOptions& ro = so.reader;
  opts.add_options()("input", po::value(&inputs)->multitoken(), "run file (.h5), or dump file(s) / export folder")(
      "out,o", po::value(&out),
      "CSV output (default: <input stem>_analysis.csv beside the input, where plot finds it)")(
      "store", "also store the table into the HDF5 run (/analysis/decomposition); without it the run is not modified")(
      "no-store", "the default (kept for old scripts): the table is not stored into the run")(
      "reference", po::value(&reference)->default_value("first_shear"),
      "strain reference: first_shear (first shear frame), first (first frame), meta (H0, D0 of the run)")(
      "transfer-point", po::value(&transfer)->default_value("auto"),
      "membrane-side point of the group (2) transfer term: auto (bonded: the membrane sphere's centre; faceted: the "
      "contact point projected onto the facet's node plane) or contact (the contact point as given)")(
      "contact-points", "left sides of Eqs. 4-5 at contact points (paper's literal form) instead of grain centres")(
      "no-self-intersection-check", "skip the CGAL self-intersection check of the membrane surface");
  add_run_source_options(opts, so);
  po::positional_options_description pos;
  pos.add("input", -1);
  po::variables_map vm;
  if (!parse_options(
          "analyze", args, opts, pos, vm, "<run.h5 | dumps...> [-o table.csv]",
          "  triaxkit analyze run.h5                 (-> run_analysis.csv; the run file is not modified)\n"
          "  triaxkit analyze run.h5 --store         (the table also into run.h5:/analysis/decomposition)\n"
          "  triaxkit analyze atoms.lammpstrj --pairs contacts.local -o pack_analysis.csv\n"
          "  triaxkit analyze atoms.liggghts --pairs pairs.local --walls walls.local --radius 5.5mm \\\n"
          "                   --confining-pressure 60kPa -o cell_analysis.csv\n"
          "  triaxkit analyze ../shared/reference/yade/data/membrane_linear_N1000   (geometry and p from the export)\n"
          "(the sample volume is never guessed: a source without its own geometry needs --radius, --diameter,\n"
          " --volume, --mesh or --volume-from hull; see docs/reanalysis.md)\n"))
    return 0;
  if (inputs.empty()) throw InputError("", "triaxkit analyze: no input given (see --help)");
  if (out.empty()) out = analysis_csv_beside(inputs.front()).string();
  // The output is checked before anything is read, and never replaces an input.
  check_output_file(out, "-o");
  check_not_an_input(out, input_files(inputs, so), "-o");
  corrections::AnalysisOptions ao = analysis_options(so, inputs.front());
  if (reference == "first_shear")
    ao.strain_reference = corrections::StrainReference::first_shear_frame;
  else if (reference == "first")
    ao.strain_reference = corrections::StrainReference::first_frame;
  else if (reference == "meta")
    ao.strain_reference = corrections::StrainReference::run_meta;
  else
    throw InputError("--reference", "'" + reference + "': expected first_shear, first or meta");
  ao.decomposition.boundary_at_contact_points = vm.count("contact-points") > 0;
  if (transfer == "contact")
    ao.decomposition.transfer_reference = corrections::TransferReference::contact_point;
  else if (transfer != "auto")
    throw InputError("--transfer-point", "'" + transfer + "': expected auto or contact");
  ao.geometry.check_self_intersection = vm.count("no-self-intersection-check") == 0;
  const bool store = vm.count("store") > 0;
  if (store && vm.count("no-store")) throw InputError("--store", "give --store or --no-store, not both");
  if (store &&
      !(inputs.size() == 1 && (ro.format.empty() || ro.format == "triaxkit_run") && is_run_file(inputs.front())))
    throw InputError("--store", "only a triaxkit HDF5 run can hold the analysis table (the CSV is written either way)");
  if (store && ::access(inputs.front().c_str(), W_OK) != 0)
    throw InputError(inputs.front(), std::string("cannot store the analysis into the run: ") + std::strerror(errno) +
                                         " (a read-only file); leave out --store to write the CSV only");
  auto src = open_source(inputs, so);
  const corrections::AnalysisReport rep = corrections::analyze_run_report(*src, ao);
  src.reset();  // with --store: HDF5 will not reopen the run for writing while it is open for reading
  corrections::write_analysis(rep.table, out, store ? std::filesystem::path(inputs.front()) : std::filesystem::path());
  std::cerr << out << ": " << rep.table.rows() << " frames, " << rep.table.columns().size() << " columns"
            << (store ? " (also stored in " + inputs.front() + ":/analysis/decomposition)" : "") << "\n";
  for (const std::string& l : source_summary(rep)) std::cerr << l << "\n";
  for (const auto& n : rep.notes) std::cerr << "note: " << n << "\n";
  print_closure_residuals(rep.table);
  std::cout << out << "\n";
  return 0;
}

}  // namespace tx::cli
