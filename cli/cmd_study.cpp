// triaxkit study: error against run time. Runs a scene at several settings of chosen keys
// (one key varied at a time, the others at the scene's values) and reports, for each run,
// the wall-clock time and the error measures: Eq. 4/5/6 closure residuals on the
// quasi-static frames, the energy-balance error, and the deviation of q(eps_a), eps_v(eps_a)
// and the membrane radial stress from the reference run of that key (its first value, which
// should be the finest setting). With --seeds N the scene's own settings also run with other
// seeds: the sample scatter, below which a deviation is not counted against a setting.
//
// Sample runs:
//   triaxkit study sample_data/scenes/default_sand.toml -o study/
//     --vary numerics.timestep_safety=0.1,0.2,0.3,0.4 --vary loading.shear_velocity=0.02m/s,0.05m/s,0.1m/s,0.2m/s
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "cli/figure.hpp"
#include "cli/options.hpp"
#include "cli/plots.hpp"
#include "cli/scene_runs.hpp"
#include "core/error.hpp"
#include "core/output_path.hpp"
#include "core/run_io.hpp"
#include "corrections/analysis.hpp"
#include "lab/compare.hpp"
#include "lab/correction_table.hpp"
#include "sim/scene.hpp"

namespace tx::cli {
namespace {

using Vec = std::vector<double>;

struct StudyRun : SceneRun {
  std::string key, value;
  bool reference = false;
  double timestep = NAN;
  double eq4 = NAN, eq5 = NAN, eq6 = NAN;  ///< mean |residual| / p over quasi-static shear frames
  double eq_max = NAN;                     ///< largest |Eq. 4-6 residual| / p on any quasi-static shear frame
  int same_as = -1;                        ///< the scene equals that earlier run's: its results, not run again
  double energy_error = NAN;  ///< |W - (dE + dK + D)| / |W| between the first and last frames with a budget
  double q_dev = NAN, eps_v_dev = NAN, mem_dev = NAN;  ///< vs the reference run
  double combined = NAN;
  Vec eps_a, q, eps_v, mem;  ///< shear curves
  double p = 0;
};

double mean_abs(const Vec& v, const std::vector<bool>& use) {
  double s = 0;
  int n = 0;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (use[i] && !std::isnan(v[i])) {
      s += std::abs(v[i]);
      ++n;
    }
  return n ? s / n : NAN;
}

const Vec* column(const Table& t, const std::string& n) {
  const Column* c = t.find(n);
  return c ? &c->values : nullptr;
}

/// RMS of (b - a) on a's abscissae within the common range, over `scale`.
double deviation(const Vec& xa, const Vec& ya, const Vec& xb, const Vec& yb, double scale) {
  if (xa.size() < 2 || xb.size() < 2 || !(scale > 0)) return NAN;
  double s = 0;
  int n = 0;
  for (std::size_t i = 0; i < xa.size(); ++i) {
    if (std::isnan(ya[i])) continue;
    const double v = corrections::interpolate(xb, yb, xa[i]);
    if (std::isnan(v)) continue;
    s += (v - ya[i]) * (v - ya[i]);
    ++n;
  }
  return n ? std::sqrt(s / n) / scale : NAN;
}

/// Reads run `index` back: closure residuals, energy budget, shear curves.
void evaluate(StudyRun& r, const std::filesystem::path& dir, std::size_t index) {
  if (r.status != "ok") return;
  const std::filesystem::path out = run_path(dir, index);
  RunReader reader(out);
  r.timestep = reader.meta().timestep;
  r.p = reader.meta().confining_pressure;
  std::vector<bool> quasi;
  std::optional<EnergyBudget> first, last;
  for (std::size_t k = 0; k < reader.frame_count(); ++k) {
    const Frame f = reader.frame(k);
    auto it = f.scalars.find("inertial_number");
    quasi.push_back(f.stage == Stage::shear && (it == f.scalars.end() || it->second <= 1e-3));
    if (f.energy && f.stage == Stage::shear) {  // membrane scenes swap their boundary before the shear
      if (!first) first = f.energy;
      last = f.energy;
    }
  }
  // The budget is cumulative from the start of consolidation: W = dE_elastic + dE_kinetic + D.
  if (first && last) {
    const double w = last->boundary_work - first->boundary_work;
    const double rhs =
        (last->elastic - first->elastic) + (last->kinetic - first->kinetic) + (last->dissipated - first->dissipated);
    if (std::abs(w) > 0) r.energy_error = std::abs(w - rhs) / std::abs(w);
  }
  corrections::AnalysisOptions ao;
  ao.source_name = out.string();
  RunReader again(out);
  const Table t = corrections::analyze_run(again, ao);
  auto get = [&](const char* n) { return column(t, n); };
  if (const Vec* v = get("eq4_static_res_frac")) r.eq4 = mean_abs(*v, quasi);
  if (const Vec* v = get("eq5_static_res_frac")) r.eq5 = mean_abs(*v, quasi);
  if (const Vec* v = get("eq6_static_res_frac")) r.eq6 = mean_abs(*v, quasi);
  for (const char* n : {"eq4_static_res_frac", "eq5_static_res_frac", "eq6_static_res_frac"})
    if (const Vec* v = get(n))
      for (std::size_t i = 0; i < v->size(); ++i)
        if (quasi[i] && !std::isnan((*v)[i]))
          r.eq_max = std::isnan(r.eq_max) ? std::abs((*v)[i]) : std::max(r.eq_max, std::abs((*v)[i]));
  const Vec *ea = get("eps_a"), *q = get("q_int"), *ev = get("eps_v"), *mem = get("eq6_left_rad");
  if (!ea || !q || !ev) return;
  for (std::size_t i : shear_path_rows(t)) {
    r.eps_a.push_back((*ea)[i]);
    r.q.push_back((*q)[i]);
    r.eps_v.push_back((*ev)[i]);
    r.mem.push_back(mem ? (*mem)[i] : NAN);
  }
}

bool is_seed(const StudyRun& r) { return r.key == "seed"; }

/// The command line of `triaxkit study`.
struct StudyArgs {
  std::string scene, out = "study";
  std::vector<std::string> vary, sets;
  int jobs = 1, seeds = 1;
  bool resume = false;
};

/// Parses the options; false when only the help was asked for.
bool parse_study_args(const Args& args, StudyArgs& a) {
  po::options_description opts("study options");
  opts.add_options()("scene", po::value(&a.scene), "scene file")("out,o", po::value(&a.out)->default_value(a.out),
                                                                 "output folder")(
      "vary", po::value(&a.vary)->composing(),
      "key=v1,v2,...: settings of one scene key (repeatable); the first value is the reference (finest)")(
      "set", po::value(&a.sets)->composing(), "override a scene key for every run")(
      "jobs,j", po::value(&a.jobs)->default_value(1),
      "runs at a time; above 1 each run is a single-threaded child process (times are then single-core times)")(
      "seeds", po::value(&a.seeds)->default_value(1),
      "N > 1: also run the scene's own settings with N-1 other seeds (same as --vary seed=s,s+1,...); their "
      "deviations from the scene's seed are the sample scatter, and deviations below it count as zero in the "
      "combined error of the Pareto front")(
      "resume", po::bool_switch(&a.resume),
      "keep the runs an earlier (interrupted) study of the same scene and settings left complete in the folder, "
      "continue the interrupted ones (from scratch if the driver refuses the restart); run only the others");
  po::positional_options_description pos;
  pos.add("scene", 1);
  po::variables_map vm;
  return parse_options("study", args, opts, pos, vm,
                       "<scene.toml> (--vary key=v1,v2,... [--vary ...] | --seeds N) [-o folder]",
                       "  triaxkit study sample_data/scenes/default_sand.toml -o study \\\n"
                       "    --vary numerics.timestep_safety=0.1,0.2,0.3,0.4\n"
                       "  triaxkit study sample_data/scenes/default_sand.toml -o seeds --seeds 3 -j 2\n");
}

/// One run per value of every --vary, the first value of each key its reference.
std::vector<StudyRun> planned_runs(const std::vector<std::string>& vary) {
  std::vector<StudyRun> runs;
  for (const auto& v : vary) {
    const auto eq = v.find('=');
    if (eq == std::string::npos) throw InputError("--vary", "'" + v + "': expected key=v1,v2,...");
    std::stringstream ss(v.substr(eq + 1));
    std::string val;
    bool first = true;
    while (std::getline(ss, val, ',')) {
      StudyRun r;
      r.key = v.substr(0, eq);
      r.value = val;
      r.reference = first;
      first = false;
      runs.push_back(r);
    }
  }
  return runs;
}

/// The resolved scene of every run; a bad --vary value fails here, before the first run.
std::vector<std::map<std::string, std::string>> canonical_scenes(const StudyArgs& a,
                                                                 const std::vector<StudyRun>& runs) {
  const std::string& scene = a.scene;
  const std::vector<std::string>& sets = a.sets;
  std::vector<std::map<std::string, std::string>> canon;
  for (const auto& r : runs) {
    std::vector<std::string> s = sets;
    s.push_back(r.key + "=" + r.value);
    try {
      canon.push_back(sim::load_scene(scene, s).canonical);
    } catch (const InputError& e) {
      if (e.location().rfind("--set", 0) != 0) throw;
      throw InputError("--vary " + r.key + "=" + r.value, e.message());  // the user wrote --vary
    }
  }
  return canon;
}

/// Runs every distinct scene (a repeat takes the results of the earlier run of the same scene).
void run_all(const StudyArgs& a, std::vector<StudyRun>& runs, const std::filesystem::path& dir) {
  const std::string& scene = a.scene;
  const std::vector<std::string>& sets = a.sets;
  const auto t_study = std::chrono::steady_clock::now();
  auto since = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t_study).count(); };
  auto report = [&](std::size_t i, const char* note = "") {
    std::fprintf(stderr, "[%zu/%zu] %s = %s: %.1f s, %s%s (study so far %.0f s)\n", i + 1, runs.size(),
                 runs[i].key.c_str(), runs[i].value.c_str(), runs[i].wall_seconds, runs[i].status.c_str(), note,
                 since());
  };
  std::vector<SceneRun*> distinct;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    runs[i].index = i;
    runs[i].sets = {runs[i].key + "=" + runs[i].value};
    if (runs[i].same_as < 0) distinct.push_back(&runs[i]);
  }
  run_scenes(scene, sets, distinct, dir, a.jobs, a.resume, [&](SceneRun& done) {
    const std::size_t i = done.index;
    evaluate(runs[i], dir, i);
    report(i, runs[i].reused ? " (kept from the earlier study)" : "");
  });
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (const int j = runs[i].same_as; j >= 0) {
      const StudyRun keep = runs[i];
      runs[i] = runs[static_cast<std::size_t>(j)];
      runs[i].key = keep.key;
      runs[i].value = keep.value;
      runs[i].reference = keep.reference;
      runs[i].same_as = j;
    }
}

/// The sample scatter: the largest deviation of another seed of the scene's settings from its seed.
struct SampleScatter {
  double q = 0, eps_v = 0, mem = 0;
  int replicas = 0;
  bool mem_measured = false;  // false: no membrane in the scene, nothing to print as 0
};

/// Deviations from each key's reference run, the sample scatter and the combined error of each run.
SampleScatter score_runs(std::vector<StudyRun>& runs) {
  for (auto& r : runs) {
    const StudyRun* ref = nullptr;
    for (const auto& c : runs)
      if (c.key == r.key && c.reference) ref = &c;
    if (!ref || r.status != "ok" || ref->status != "ok") continue;
    double qmax = 0;
    for (double v : ref->q) qmax = std::max(qmax, std::abs(v));
    r.q_dev = deviation(ref->eps_a, ref->q, r.eps_a, r.q, qmax);
    r.eps_v_dev = deviation(ref->eps_a, ref->eps_v, r.eps_a, r.eps_v, 1.0);
    r.mem_dev = deviation(ref->eps_a, ref->mem, r.eps_a, r.mem, ref->p);
  }
  // Sample scatter: how far other seeds of the same settings lie from the scene's seed. A
  // packing is chaotic, so any change of the arithmetic gives another realisation, and a
  // deviation of that size says nothing about the setting.
  SampleScatter sc;
  double &q_floor = sc.q, &eps_v_floor = sc.eps_v, &mem_floor = sc.mem;
  int& replicas = sc.replicas;
  for (const auto& r : runs)
    if (is_seed(r) && !r.reference && r.status == "ok") {
      ++replicas;
      if (!std::isnan(r.q_dev)) q_floor = std::max(q_floor, r.q_dev);
      if (!std::isnan(r.eps_v_dev)) eps_v_floor = std::max(eps_v_floor, r.eps_v_dev);
      if (!std::isnan(r.mem_dev)) {
        mem_floor = std::max(mem_floor, r.mem_dev);
        sc.mem_measured = true;
      }
    }
  auto excess = [](double dev, double floor) { return std::isnan(dev) ? dev : std::max(0.0, dev - floor); };
  for (auto& r : runs) {
    if (is_seed(r) || r.status != "ok") continue;  // a replica is another sample, not a setting
    // a run with no quasi-static frame has no closure residual to show: it is not accurate,
    // and must not reach the front on its curve deviations alone
    if (std::isnan(r.eq4) && std::isnan(r.eq5) && std::isnan(r.eq6)) {
      r.status += ", no quasi-static frame (I > 1e-3)";
      continue;
    }
    // One number for the Pareto front: the largest of the relative measures.
    r.combined = 0;
    for (double e : {excess(r.q_dev, q_floor), 10 * excess(r.eps_v_dev, eps_v_floor), excess(r.mem_dev, mem_floor),
                     r.eq4, r.eq5, r.eq6, r.energy_error})
      if (!std::isnan(e)) r.combined = std::max(r.combined, e);
  }
  return sc;
}

/// Cost on the front: the wall time, but for the scene's own settings the median over its
/// seeds (one run's time swings by +-15 % with the machine's load; the seeds measure it).
std::vector<double> front_costs(const std::vector<StudyRun>& runs, int replicas) {
  std::vector<double> cost(runs.size());
  for (std::size_t i = 0; i < runs.size(); ++i) cost[i] = runs[i].wall_seconds;
  int base = -1;  // the run of the scene's own settings
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (is_seed(runs[i]) && runs[i].reference) base = runs[i].same_as >= 0 ? runs[i].same_as : static_cast<int>(i);
  if (base >= 0 && replicas > 0) {
    Vec times{runs[static_cast<std::size_t>(base)].wall_seconds};
    for (const auto& r : runs)
      if (is_seed(r) && !r.reference && r.status == "ok") times.push_back(r.wall_seconds);
    std::sort(times.begin(), times.end());
    const double median =
        times.size() % 2 ? times[times.size() / 2] : 0.5 * (times[times.size() / 2 - 1] + times[times.size() / 2]);
    for (std::size_t i = 0; i < runs.size(); ++i)
      if (static_cast<int>(i) == base || runs[i].same_as == base) cost[i] = median;
  }
  return cost;
}

/// One front per varied key: each key's runs differ from the scene in that key alone, and
/// their deviations are measured against that key's reference.
std::vector<bool> pareto_front(const std::vector<StudyRun>& runs, const std::vector<double>& cost) {
  std::vector<bool> pareto(runs.size(), false);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (std::isnan(runs[i].combined)) continue;
    bool dominated = false;
    for (std::size_t j = 0; j < runs.size() && !dominated; ++j)
      dominated = j != i && runs[j].key == runs[i].key && !std::isnan(runs[j].combined) && cost[j] <= cost[i] &&
                  runs[j].combined <= runs[i].combined && (cost[j] < cost[i] || runs[j].combined < runs[i].combined);
    pareto[i] = !dominated;
  }
  return pareto;
}

/// study.csv and study.md; returns the markdown.
std::string write_study_table(const std::vector<StudyRun>& runs, const std::vector<double>& cost,
                              const std::vector<bool>& pareto, const SampleScatter& sc,
                              const std::filesystem::path& dir) {
  const double q_floor = sc.q, eps_v_floor = sc.eps_v, mem_floor = sc.mem;
  const int replicas = sc.replicas;
  Table t;
  Column &idx = t.add("run", "1"), &wall = t.add("wall_time", "s"), &dt = t.add("timestep", "s"),
         &e4 = t.add("eq4_residual_mean", "1"), &e5 = t.add("eq5_residual_mean", "1"),
         &e6 = t.add("eq6_residual_mean", "1"), &en = t.add("energy_error", "1"), &qd = t.add("q_deviation", "1"),
         &vd = t.add("eps_v_deviation", "1"), &md = t.add("membrane_deviation", "1"),
         &cb = t.add("combined_error", "1"), &pf = t.add("pareto", "1"), &mx = t.add("residual_max", "1"),
         &sa = t.add("same_as_run", "1"), &ct = t.add("front_time", "s");
  std::ostringstream markdown;
  markdown << "| # | key | value | wall [s] | front time [s] | dt [s] | Eq.4 res | Eq.5 res | Eq.6 res | energy err | "
              "q dev | "
              "eps_v dev | membrane dev | max res | combined | Pareto | status |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  auto pct = [](double v) {
    char b[32];
    if (std::isnan(v)) return std::string("–");
    std::snprintf(b, sizeof b, "%.3g %%", 100 * v);
    return std::string(b);
  };
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const StudyRun& r = runs[i];
    idx.values.push_back(static_cast<double>(i));
    wall.values.push_back(r.wall_seconds);
    dt.values.push_back(r.timestep);
    e4.values.push_back(r.eq4);
    e5.values.push_back(r.eq5);
    e6.values.push_back(r.eq6);
    en.values.push_back(r.energy_error);
    qd.values.push_back(r.q_dev);
    vd.values.push_back(r.eps_v_dev);
    md.values.push_back(r.mem_dev);
    cb.values.push_back(r.combined);
    pf.values.push_back(pareto[i] ? 1 : 0);
    mx.values.push_back(r.eq_max);
    sa.values.push_back(r.same_as >= 0 ? r.same_as : NAN);
    ct.values.push_back(cost[i]);
    char b[64];
    std::snprintf(b, sizeof b, "%.1f", r.wall_seconds);
    char d[32];
    std::snprintf(d, sizeof d, "%.3g", r.timestep);
    char c[32];
    std::snprintf(c, sizeof c, "%.1f", cost[i]);
    markdown << "| " << i << " | `" << r.key << "` | " << r.value << (r.reference ? " (ref)" : "") << " | " << b
             << " | " << (is_seed(r) ? "–" : c) << " | " << d << " | " << pct(r.eq4) << " | " << pct(r.eq5) << " | "
             << pct(r.eq6) << " | " << pct(r.energy_error) << " | " << pct(r.q_dev) << " | " << pct(r.eps_v_dev)
             << " | " << pct(r.mem_dev) << " | " << pct(r.eq_max) << " | " << pct(r.combined) << " | "
             << (pareto[i] ? "yes" : "") << " | " << r.status
             << (r.same_as >= 0 ? " (run " + std::to_string(r.same_as) + ")" : "") << " |\n";
  }
  markdown << "\n";
  if (replicas > 0)
    markdown << "Sample scatter (" << replicas << " other seed" << (replicas > 1 ? "s" : "")
             << " at the scene's settings, largest deviation from its seed): q " << pct(q_floor) << ", eps_v "
             << pct(eps_v_floor)
             << (sc.mem_measured ? ", membrane " + pct(mem_floor) : ", membrane absent (no membrane)")
             << ". The combined error counts only the part of a deviation above it, with the closure residuals and the "
                "energy error (eps_v x 10); the seed rows are samples, not settings, and stay off the front. The front "
                "time of the scene's own settings is the median over its seeds.\n";
  else
    markdown << "No sample scatter measured (--seeds 1): the deviations in the combined error include the chaotic "
                "scatter between realisations of the sample; --seeds 3 measures it.\n";
  markdown << "Pareto: not dominated in (front time, combined error) among the runs of the same key.\n";
  t.write_csv(dir / "study.csv");
  {
    std::ofstream o(dir / "study.md");
    o << markdown.str();
  }
  return markdown.str();
}

/// The combined error of each run against its front time, with each key's Pareto front.
void study_figure(const std::vector<StudyRun>& runs, const std::vector<double>& cost, const std::vector<bool>& pareto,
                  const std::string& scene, const std::filesystem::path& dir) {
  Figure fig{"study_error_vs_time",
             "Error against run time - " + std::filesystem::path(scene).stem().string(),
             "wall-clock run time [s] (scene settings: median over seeds)",
             "combined error (largest relative measure) [%]",
             "",
             {}};
  std::map<std::string, Series> by_key;
  std::map<std::string, std::vector<std::pair<double, double>>> fronts;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (std::isnan(runs[i].combined)) continue;
    Series& s = by_key[runs[i].key];
    s.label = runs[i].key;
    s.style = "points pointsize 2";
    s.x.push_back(cost[i]);
    s.y.push_back(100 * runs[i].combined);
    if (pareto[i]) fronts[runs[i].key].emplace_back(cost[i], 100 * runs[i].combined);
  }
  for (auto& [k, s] : by_key) fig.series.push_back(s);
  for (auto& [k, fp] : fronts) {
    std::sort(fp.begin(), fp.end());
    Series front{"Pareto front: " + k, {}, {}, false, "lines dashtype 2"};
    for (const auto& [x, y] : fp) {
      front.x.push_back(x);
      front.y.push_back(y);
    }
    fig.series.push_back(front);
  }
  if (!fig.series.empty()) render(fig, dir);
}

}  // namespace

int cmd_study(const Args& args) {
  StudyArgs a;
  if (!parse_study_args(args, a)) return 0;
  if (a.seeds < 1) throw InputError("--seeds", std::to_string(a.seeds) + ": must be at least 1");
  // --seeds alone is a study of the sample scatter: the scene's settings with N seeds.
  if (a.scene.empty() || (a.vary.empty() && a.seeds < 2))
    throw InputError("", "triaxkit study: give a scene and at least one --vary, or --seeds N > 1");
  if (a.seeds > 1) {
    const auto base_seed = sim::load_scene(a.scene, a.sets).seed;
    std::string v = "seed=";
    for (int k = 0; k < a.seeds; ++k) v += (k ? "," : "") + std::to_string(base_seed + static_cast<std::uint64_t>(k));
    a.vary.push_back(v);
  }
  const std::filesystem::path dir = a.out;
  check_output_dir(dir, "-o");
  std::vector<StudyRun> runs = planned_runs(a.vary);
  (void)sim::load_scene(a.scene, a.sets);  // bad scene or key: fail before the first run
  // One-at-a-time variation repeats the base scene once per key (its own value in each
  // list): run each distinct scene once.
  const std::vector<std::map<std::string, std::string>> canon = canonical_scenes(a, runs);
  std::filesystem::create_directories(dir);  // after every check: a refused study leaves no folder
  for (std::size_t i = 0; i < runs.size(); ++i)
    for (std::size_t j = 0; j < i && runs[i].same_as < 0; ++j)
      if (canon[j] == canon[i] && runs[j].same_as < 0) runs[i].same_as = static_cast<int>(j);
  run_all(a, runs, dir);
  const SampleScatter sc = score_runs(runs);
  const std::vector<double> cost = front_costs(runs, sc.replicas);
  const std::vector<bool> pareto = pareto_front(runs, cost);
  const std::string markdown = write_study_table(runs, cost, pareto, sc, dir);
  study_figure(runs, cost, pareto, a.scene, dir);
  std::cout << markdown << "\n" << (dir / "study.csv").string() << "\n";
  return 0;
}

}  // namespace tx::cli
