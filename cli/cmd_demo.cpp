// triaxkit demo: the README's main job. Runs the bundled default scene (faceted membrane),
// optionally the same sample with the bonded-sphere membrane, analyses the runs, and writes
// the figures, the Eq. 7 fit, a correction table and ParaView files into one folder.
//
// Sample runs:
//   triaxkit demo --out out/demo                       (faceted membrane, about 4 minutes)
//   triaxkit demo --out out/demo --with-bonded         (also the bonded lattice, about 10 more)
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "cli/plots.hpp"
#include "cli/xdmf.hpp"
#include "core/error.hpp"
#include "core/error.hpp"
#include "core/output_path.hpp"
#include "core/run_io.hpp"
#include "corrections/analysis.hpp"
#include "lab/correction_table.hpp"
#include "lab/eq7_fit.hpp"
#include "sim/driver.hpp"
#include "sim/scene.hpp"

namespace tx::cli {
namespace {

std::filesystem::path default_scene() {
  const std::filesystem::path rel = "sample_data/scenes/default_sand.toml";
  if (std::filesystem::exists(rel)) return rel;
  return std::filesystem::path(TX_SOURCE_DIR) / rel;
}

AnalysedRun simulate_and_analyse(const std::filesystem::path& scene_path, const std::vector<std::string>& sets,
                                 const std::filesystem::path& out, bool quiet, int threads,
                                 std::vector<std::string>& timings) {
  const sim::Scene scene = sim::load_scene(scene_path, sets);
  std::filesystem::remove(out);  // the demo owns its folder; a new run replaces the old one at rename
  std::filesystem::path partial = out;
  partial += ".partial";
  std::filesystem::remove(partial);
  sim::SimulationOptions so;
  so.output = out;
  so.quiet = quiet;
  so.threads = threads;
  sim::RunSummary s;
  try {
    s = sim::run_simulation(scene, so);
  } catch (const sim::SimulationError& e) {
    throw InputError(scene_path.string(), std::string("simulation stopped: ") + e.what());
  }
  std::fprintf(stderr, "%s: %zu grains, %lld steps, %zu frames in %.1f s (%.3g particle-steps/s), dt = %.3g s\n",
               out.string().c_str(), s.grains, static_cast<long long>(s.steps), s.frames, s.wall_seconds,
               s.particle_steps_per_second, s.timestep);
  for (const auto& w : s.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "- `%s`: %zu grains, %lld steps, %.0f s wall on %d threads (%s), %.3g particle-steps/s\n",
                  out.filename().string().c_str(), s.grains, static_cast<long long>(s.steps), s.wall_seconds, s.threads,
                  s.threads_source.c_str(), s.particle_steps_per_second);
    timings.push_back(buf);
  }
  write_xdmf(out);
  auto reader = std::make_unique<RunReader>(out);
  corrections::AnalysisOptions ao;
  ao.source_name = out.string();
  const corrections::AnalysisReport rep = corrections::analyze_run_report(*reader, ao);
  AnalysedRun r;
  r.meta = reader->meta();
  reader.reset();
  std::filesystem::path csv = out;
  csv.replace_extension("");
  csv += "_analysis.csv";
  corrections::write_analysis(rep.table, csv, {});  // beside the run, which is never rewritten
  for (const auto& n : rep.notes) std::fprintf(stderr, "note: %s\n", n.c_str());
  r.name = r.meta.name.empty() ? out.stem().string() : r.meta.name;
  r.table = rep.table;
  return r;
}

/// Largest |value| of a column over the shear frames (NaN if absent).
double max_abs(const Table& t, const std::string& name) {
  const Column* c = t.find(name);
  const std::vector<bool> shear = shear_rows(t);
  double m = NAN;
  if (c)
    for (std::size_t i = 0; i < c->values.size(); ++i) {
      const double v = c->values[i];
      if (std::isnan(v) || !shear[i]) continue;
      m = std::isnan(m) ? std::abs(v) : std::max(m, std::abs(v));
    }
  return m;
}

}  // namespace

int cmd_demo(const Args& args) {
  po::options_description opts("demo options");
  std::string out = "out/demo", scene;
  std::vector<std::string> sets;
  opts.add_options()("out,o", po::value(&out)->default_value(out), "output folder")(
      "scene", po::value(&scene), "scene file (default: sample_data/scenes/default_sand.toml)")(
      "set", po::value(&sets)->composing(), "override a scene key (repeatable)")(
      "with-bonded", "also run the bonded-sphere membrane on the same sample (slow: about 10 more minutes)")(
      "quiet,q", "no progress bars")("threads", po::value<int>(),
                                     "OpenMP threads of each run (default: OMP_NUM_THREADS, else all cores)");
  po::variables_map vm;
  if (!parse_options("demo", args, opts, {}, vm, "[--out folder] [--with-bonded]", "  triaxkit demo --out out/demo\n"))
    return 0;
  const std::filesystem::path dir = out;
  check_output_dir(dir, "--out");
  std::filesystem::create_directories(dir);
  const std::filesystem::path scene_path = scene.empty() ? default_scene() : std::filesystem::path(scene);
  const bool quiet = vm.count("quiet") > 0;
  const int threads = vm.count("threads") ? thread_count(vm["threads"].as<int>()) : 0;
  std::vector<std::string> timings;
  std::vector<AnalysedRun> runs;
  std::string bonded_failure;
  std::fprintf(stderr, "[1/4] faceted membrane (about 4-5 minutes on 2 free cores): %s\n", scene_path.string().c_str());
  runs.push_back(simulate_and_analyse(scene_path, sets, dir / "faceted.h5", quiet, threads, timings));
  if (vm.count("with-bonded")) {
    std::fprintf(stderr, "[2/4] bonded-sphere membrane, same sample\n");
    std::vector<std::string> s2 = sets;
    s2.push_back("lateral.model=bonded");
    s2.push_back("name=" + runs.front().name + "_bonded");
    try {
      runs.push_back(simulate_and_analyse(scene_path, s2, dir / "bonded.h5", quiet, threads, timings));
    } catch (const InputError& e) {
      // the faceted results stand on their own: report the bonded run's diagnosis and go on
      bonded_failure = e.what();
      std::fprintf(stderr, "bonded run stopped, figures show the faceted run only: %s\n", e.what());
    }
  }
  std::fprintf(stderr, "[3/4] figures\n");
  const PlotResult figs = make_figures(runs, dir / "figures");
  std::fprintf(stderr, "[4/4] Eq. 7 fit and correction table\n");
  std::ostringstream summary;
  summary << "# triaxkit demo\n\nScene: `" << scene_path.string() << "`\n\nRuns:\n\n";
  for (const auto& t : timings) summary << t;
  summary << "\n";
  if (!bonded_failure.empty()) summary << "The bonded-sphere run stopped: " << bonded_failure << "\n\n";
  summary << "Closure residuals on the shear frames as static equilibrium (resultant terms taken as zero), "
          << "largest over the frames, as a fraction of p:\n\n| run | frames | Eq. 4 | Eq. 5 | Eq. 6 "
             "|\n|---|---|---|---|---|\n";
  for (const auto& r : runs) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "| %s | %zu | %.3g %% of p | %.3g %% of p | %.3g %% of p |\n", r.name.c_str(),
                  r.table.rows(), 100 * max_abs(r.table, "eq4_static_res_frac"),
                  100 * max_abs(r.table, "eq5_static_res_frac"), 100 * max_abs(r.table, "eq6_static_res_frac"));
    summary << buf;
  }
  const AnalysedRun& main_run = runs.front();
  try {
    const corrections::Eq7Data d = eq7_data(main_run);
    const corrections::Eq7Fit f = corrections::fit_eq7(d, corrections::StrainRange{0.0, 1.0});
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "\nEq. 7 fit (%s, shear frames): k = %.3f +- %.3f (R^2 %.4f, %zu frames); closed form "
                  "p(1 - H A_end/V): rms residual %.3g Pa, least-squares k of the closed form %.3f.\n",
                  main_run.name.c_str(), f.k, f.k_stderr, f.r2, f.n, f.closed_form.rms, f.k_closed_form);
    summary << buf;
  } catch (const std::exception& e) {
    summary << "\nEq. 7 fit not possible: " << e.what() << "\n";
  }
  if (main_run.meta.membrane) {
    corrections::CorrectionTableSpec spec;
    spec.youngs_modulus = main_run.meta.membrane->youngs_modulus;
    spec.thickness = main_run.meta.membrane->thickness;
    spec.poisson_ratio = main_run.meta.membrane->poisson_ratio;
    spec.diameter = main_run.meta.initial_diameter;
    spec.height = main_run.meta.initial_height;
    spec.cell_pressures = {main_run.meta.confining_pressure};
    std::vector<double> ea, ev;
    const auto& a = main_run.table.find("eps_a")->values;
    const auto& v = main_run.table.find("eps_v")->values;
    for (std::size_t i : shear_path_rows(main_run.table))
      if (!std::isnan(v[i])) {
        ea.push_back(a[i]);
        ev.push_back(v[i]);
      }
    for (double s : {0.0, 0.01, 0.02, 0.05, 0.075, 0.1, 0.15, 0.2})
      if (!ea.empty() && s >= ea.front() && s <= ea.back()) spec.eps_a_steps.push_back(s);
    if (ea.size() >= 2 && !spec.eps_a_steps.empty()) {
      const Table t = corrections::correction_table(spec, ea, ev);
      t.write_csv(dir / "corrections.csv");
      corrections::write_markdown(t, dir / "corrections.md");
      summary << "\nCorrection table along the DEM strain path: `corrections.csv`, `corrections.md`.\n";
    }
  }
  summary << "\nFigures (`figures/`, PNG + SVG, data as CSV and gnuplot script beside each):\n\n";
  for (const auto& p : figs.figures) summary << "- `" << std::filesystem::relative(p, dir).string() << "`\n";
  for (const auto& s : figs.skipped) summary << "- skipped " << s << "\n";
  summary << "\nParaView: open `faceted.xdmf`" << (runs.size() > 1 ? " and `bonded.xdmf`" : "") << ".\n";
  {
    std::ofstream o(dir / "summary.md");
    o << summary.str();
  }
  std::cout << summary.str() << "\nAll outputs are in " << dir.string() << "/ (start with summary.md)\n";
  return 0;
}

}  // namespace tx::cli
