// triaxkit calibrate: fits scene keys (e.g. the grain friction) to a lab test. The scene runs
// at the lab's cell pressure; each key in turn (the later ones with the earlier ones at their
// calibrated values) is searched on its range: a grid brackets the best value, golden-section
// steps narrow the bracket. At every value the scene runs with --seeds samples; the objective
// is the RMS difference of the seed-mean phi at peak and critical state (optionally the eps_v
// slope) from the lab's, within the strain range both share. The calibrated value comes from
// a local linear model of phi against the key, with its scatter from the seeds; the scene is
// run again there (--seeds samples) and compared with the lab.
//
// Sample runs:
//   triaxkit calibrate sample_data/scenes/default_sand.toml -o calibration --jobs 2
//     --lab sample_data/lab/CD_100kPa.csv --no-header --axial 1:mm --load 2:kN --volume 3:cm3
//     --volume-sign expansion --cell 100kPa --height 200mm --diameter 100mm
//     --vary materials.grain_grain.friction=0.1:0.6
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <numbers>
#include <sstream>

#include "cli/figure.hpp"
#include "cli/lab_figures.hpp"
#include "cli/lab_options.hpp"
#include "cli/options.hpp"
#include "cli/plots.hpp"
#include "cli/scene_runs.hpp"
#include "core/error.hpp"
#include "core/output_path.hpp"
#include "core/units.hpp"
#include "lab/lab_data.hpp"
#include "lab/lab_dem.hpp"
#include "sim/scene.hpp"

namespace tx::cli {
namespace {

namespace tc = corrections;
constexpr double kDeg = 180 / std::numbers::pi;

/// key=lo:hi, the bounds as numbers with an optional common unit suffix ("0.03m/s:0.06m/s").
struct KeyRange {
  std::string key, unit;
  double lo = 0, hi = 0;
  std::string text(double v) const {
    char b[64];
    std::snprintf(b, sizeof b, "%.6g", v);
    return b + unit;
  }
};

KeyRange parse_range(const std::string& v) {
  const auto eq = v.find('=');
  const auto colon = v.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || colon == std::string::npos)
    throw InputError("--vary", "'" + v + "': expected key=lo:hi, e.g. materials.grain_grain.friction=0.1:0.6");
  KeyRange r;
  r.key = v.substr(0, eq);
  auto number = [&](const std::string& s, std::string& unit) {
    char* end = nullptr;
    const double x = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || !std::isfinite(x)) throw InputError("--vary", "'" + v + "': '" + s + "' is not a number");
    unit = end;
    return x;
  };
  std::string ulo, uhi;
  r.lo = number(v.substr(eq + 1, colon - eq - 1), ulo);
  r.hi = number(v.substr(colon + 1), uhi);
  if (ulo != uhi)
    throw InputError("--vary", "'" + v + "': the bounds have different units ('" + ulo + "', '" + uhi + "')");
  r.unit = ulo;
  if (!(r.lo < r.hi)) throw InputError("--vary", "'" + v + "': expected lo < hi");
  return r;
}

/// One run of the calibration and what it gave.
struct CalRun : SceneRun {
  std::string key;
  double x = 0;
  std::uint64_t seed = 0;
  bool verification = false;
  tc::CurveStates states;
  bool evaluated = false;
};

double mean(const std::vector<double>& v) {
  double s = 0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      s += x;
      ++n;
    }
  return n ? s / n : NAN;
}
double stdev(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      s += (x - m) * (x - m);
      ++n;
    }
  return n > 1 ? std::sqrt(s / (n - 1)) : NAN;
}

/// The seed-mean states of one value (phi and slope averaged; NaN when no seed ran).
tc::CurveStates mean_states(const std::vector<const CalRun*>& rs) {
  std::vector<double> pk, cs, sl;
  for (const CalRun* r : rs)
    if (r->evaluated) {
      pk.push_back(r->states.states.peak.phi);
      cs.push_back(r->states.states.critical.phi);
      sl.push_back(r->states.eps_v_slope);
    }
  tc::CurveStates m;
  m.states.peak.phi = mean(pk);
  m.states.critical.phi = mean(cs);
  m.eps_v_slope = mean(sl);
  return m;
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

/// The local linear model through the values within one grid spacing of the best one.
std::vector<tc::CalibrationPoint> local_model(const std::vector<tc::CalibrationPoint>& points,
                                              const tc::BracketSearch& search, double spacing,
                                              const tc::CurveStates& lab, const tc::ObjectiveOptions& obj,
                                              const KeyRange& k, tc::CalibrationFit& fit, std::string& error) {
  std::vector<tc::CalibrationPoint> near;
  for (const auto& p : points)
    if (std::abs(p.x - search.best_x()) <= spacing * (1 + 1e-9) && !p.seeds.empty()) near.push_back(p);
  try {
    fit = tc::fit_calibration(near, lab, obj, k.lo, k.hi);
  } catch (const InputError& e) {
    error = e.what();
    fit.x = search.best_x();
  }
  return near;
}

}  // namespace

int cmd_calibrate(const Args& args) {
  po::options_description opts("calibrate options");
  std::string scene, out = "calibration", match = "peak,cs";
  std::vector<std::string> vary, sets;
  LabArgs lab;
  std::string mem_e, mem_t, mem_nu = "0.5";
  int jobs = 1, seeds = 2, grid = 3, max_points = 8;
  double tol = NAN, weight = 10, cs_window = 0.05;
  bool resume = false, keep_pressure = false, no_verify = false;
  opts.add_options()("scene", po::value(&scene), "scene file")("out,o", po::value(&out)->default_value(out),
                                                               "output folder")(
      "vary", po::value(&vary)->composing(),
      "key=lo:hi: a scene key and its range (repeatable: the keys are calibrated one after the other)")(
      "set", po::value(&sets)->composing(), "override a scene key for every run")(
      "jobs,j", po::value(&jobs)->default_value(1),
      "runs at a time; above 1 each run is a single-threaded child process")(
      "seeds", po::value(&seeds)->default_value(2),
      "samples (seeds) per value: their mean is matched, their scatter gives the value's uncertainty")(
      "grid", po::value(&grid)->default_value(3), "values of the first, bracketing pass over the range")(
      "tol", po::value(&tol), "stop when the bracket is narrower than this (default: range / 25)")(
      "max-points", po::value(&max_points)->default_value(8), "most values tried per key (grid included)")(
      "match", po::value(&match)->default_value(match),
      "what to match: peak, cs (critical state), dilatancy; comma separated")(
      "dilatancy-weight", po::value(&weight)->default_value(10), "degrees per unit difference of the eps_v slope")(
      "cs-window", po::value(&cs_window)->default_value(0.05, "0.05"),
      "critical state: mean over the last CS_WINDOW of eps_a")(
      "membrane-E", po::value(&mem_e), "lab membrane E_m: match the lab's thin-shell corrected phi (else as measured)")(
      "membrane-t", po::value(&mem_t), "lab membrane thickness t_m")(
      "membrane-nu", po::value(&mem_nu)->default_value("0.5"), "lab membrane Poisson ratio")(
      "keep-pressure", po::bool_switch(&keep_pressure), "run at the scene's confining pressure, not the lab's")(
      "no-verify", po::bool_switch(&no_verify), "do not run the scene again at the calibrated value")(
      "resume", po::bool_switch(&resume),
      "keep the complete runs an earlier calibration of the same scene left in the folder, continue its interrupted "
      "ones");
  add_lab_options(opts, lab);
  po::positional_options_description pos;
  pos.add("scene", 1);
  po::variables_map vm;
  if (!parse_options("calibrate", args, opts, pos, vm, "<scene.toml> --lab FILE [mapping] --vary key=lo:hi [-o folder]",
                     "  triaxkit calibrate sample_data/scenes/default_sand.toml -o calibration --jobs 2 \\\n"
                     "    --lab sample_data/lab/CD_100kPa.csv --no-header --axial 1:mm --load 2:kN --volume 3:cm3 \\\n"
                     "    --volume-sign expansion --cell 100kPa --height 200mm --diameter 100mm \\\n"
                     "    --vary materials.grain_grain.friction=0.1:0.6\n"))
    return 0;
  if (scene.empty() || vary.empty())
    throw InputError("", "triaxkit calibrate: give a scene, --lab and at least one --vary");
  if (seeds < 1) throw InputError("--seeds", std::to_string(seeds) + ": must be at least 1");
  tc::ObjectiveOptions obj;
  obj.peak = obj.critical = false;
  {
    std::stringstream ss(match);
    for (std::string m; std::getline(ss, m, ',');) {
      if (m == "peak")
        obj.peak = true;
      else if (m == "cs")
        obj.critical = true;
      else if (m == "dilatancy")
        obj.dilatancy = true;
      else
        throw InputError("--match", "'" + m + "': expected peak, cs or dilatancy");
    }
  }
  obj.dilatancy_weight_deg = weight;
  std::vector<KeyRange> keys;
  for (const auto& v : vary) keys.push_back(parse_range(v));
  // The lab test and its targets.
  const tc::LabTest lt = read_lab(lab);
  double me = NAN, mt = NAN;
  if (!mem_e.empty() || !mem_t.empty()) {
    if (mem_e.empty() || mem_t.empty()) throw InputError("--membrane-E", "--membrane-E and --membrane-t go together");
    me = parse_quantity(mem_e, Dim::pressure, "--membrane-E", true);
    mt = parse_quantity(mem_t, Dim::length, "--membrane-t", true);
  }
  const LabCurveSet lab_set = lab_curve_set(lt, me, mt, parse_quantity(mem_nu, Dim::dimensionless, "--membrane-nu"));
  const tc::TestCurves& lab_curves = lab_set.corrected.empty() ? lab_set.measured : lab_set.corrected.front().second;
  const std::string lab_kind = lab_set.corrected.empty() ? "as measured" : "thin-shell corrected";
  const tc::TestDescription lab_desc = tc::describe_lab(lt, me, mt);
  if (!keep_pressure) {
    sets.push_back("loading.confining_pressure=" + fmt("%.6g", lab_desc.cell_pressure / 1e3) + "kPa");
    std::cerr << "note: the scene runs at the lab's cell pressure, " << fmt("%.4g", lab_desc.cell_pressure / 1e3)
              << " kPa (--keep-pressure for the scene's own)\n";
  }
  const sim::Scene base = sim::load_scene(scene, sets);  // bad scene or key: fail before the first run
  for (const auto& k : keys)
    (void)sim::load_scene(scene, [&] {
      auto s = sets;
      s.push_back(k.key + "=" + k.text(k.lo));
      return s;
    }());
  const tc::StateOptions so{cs_window};
  const double eps_max = std::min(lab_desc.eps_a_max, base.target_axial_strain);
  const tc::CurveStates lab_states = tc::states_up_to(lab_curves, eps_max, so);
  std::fprintf(stderr,
               "lab %s (%s): peak phi %.2f deg at eps_a %.3g %%, critical state phi %.2f deg (+- %.2f over the "
               "window), eps_v slope %.3f, within eps_a <= %.3g %%\n",
               lt.name.c_str(), lab_kind.c_str(), lab_states.states.peak.phi * kDeg, 100 * lab_states.states.peak.eps_a,
               lab_states.states.critical.phi * kDeg, lab_states.phi_cs_spread * kDeg, lab_states.eps_v_slope,
               100 * eps_max);

  const std::filesystem::path dir = out;
  check_output_dir(dir, "-o");  // an existing file or a read-only folder: exit 2, one line
  std::filesystem::create_directories(dir);
  std::vector<std::unique_ptr<CalRun>> all;
  const auto t0 = std::chrono::steady_clock::now();
  auto since = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  bool warned = false;
  // Runs the scene at these values of `key` (each with every seed) and evaluates them.
  auto run_values = [&](const KeyRange& k, const std::vector<std::string>& fixed, const std::vector<double>& xs,
                        bool verify) {
    std::vector<SceneRun*> batch;
    std::vector<std::vector<const CalRun*>> by_value(xs.size());
    for (std::size_t v = 0; v < xs.size(); ++v)
      for (int s = 0; s < seeds; ++s) {
        auto r = std::make_unique<CalRun>();
        r->key = k.key;
        r->x = xs[v];
        r->seed = base.seed + static_cast<std::uint64_t>(s);
        r->verification = verify;
        r->sets = fixed;
        r->sets.push_back(k.key + "=" + k.text(xs[v]));
        r->sets.push_back("seed=" + std::to_string(r->seed));
        // the same scene run before (e.g. the calibrated value at an end of the range): its result
        const auto same = std::find_if(all.begin(), all.end(), [&](const auto& o) { return o->sets == r->sets; });
        if (same != all.end()) {
          by_value[v].push_back(same->get());
          continue;
        }
        r->index = all.size();
        by_value[v].push_back(r.get());
        batch.push_back(r.get());
        all.push_back(std::move(r));
      }
    run_scenes(scene, sets, batch, dir, jobs, resume, [&](SceneRun& done) {
      CalRun& r = static_cast<CalRun&>(done);
      if (r.status == "ok") {
        try {
          const AnalysedRun a = load_analysed_run(run_path(dir, r.index));
          const DemCurveSet d = dem_curve_set(a);
          const tc::TestCurves& c = d.internal.eps_a.empty() ? d.lab_like : d.internal;
          r.states = tc::states_up_to(c, eps_max, so);
          r.evaluated = true;
          if (!warned) {  // the lab against the scene, once (the cell pressure is the lab's by construction)
            warned = true;
            for (const auto& w : tc::check_consistency(lab_desc, tc::describe_run(a.name, a.meta, d.lab_like)))
              std::cerr << "warning: " << w.message << "\n";
          }
        } catch (const InputError& e) {
          r.status = std::string("not analysable: ") + e.what();
        }
      }
      if (!r.note.empty()) std::fprintf(stderr, "[run %zu] note: %s\n", r.index, r.note.c_str());
      std::fprintf(
          stderr,
          "[run %zu] %s = %s, seed %llu: %.0f s, %s%s; phi peak %.2f, cs %.2f deg (calibration so far %.0f s)\n",
          r.index, r.key.c_str(), k.text(r.x).c_str(), static_cast<unsigned long long>(r.seed), r.wall_seconds,
          r.status.c_str(),
          r.reused      ? " (kept from the earlier calibration)"
          : r.continued ? " (continued an interrupted run: the time of the continuation)"
                        : "",
          r.evaluated ? r.states.states.peak.phi * kDeg : NAN, r.evaluated ? r.states.states.critical.phi * kDeg : NAN,
          since());
    });
    return by_value;
  };

  std::ostringstream md;
  md << "# Calibration of " << std::filesystem::path(scene).filename().string() << " against " << lt.name << "\n\n"
     << "Lab (" << lab_kind << ", eps_a <= " << fmt("%.3g", 100 * eps_max) << " %): peak phi "
     << fmt("%.2f", lab_states.states.peak.phi * kDeg) << " deg at eps_a "
     << fmt("%.3g", 100 * lab_states.states.peak.eps_a) << " %, critical state phi "
     << fmt("%.2f", lab_states.states.critical.phi * kDeg) << " deg (spread over the window "
     << fmt("%.2f", lab_states.phi_cs_spread * kDeg) << " deg), eps_v slope " << fmt("%.3f", lab_states.eps_v_slope)
     << ". Matched: " << match << "; " << seeds << " seed" << (seeds > 1 ? "s" : "") << " per value; DEM phi from the "
     << "internal (Love-Weber) stresses; the scene at "
     << fmt("%.4g", (keep_pressure ? base.confining_pressure : lab_desc.cell_pressure) / 1e3) << " kPa.\n\n";
  std::vector<std::string> fixed;  // calibrated keys, for the later ones
  std::vector<DemCurveSet> verified;
  for (const KeyRange& k : keys) {
    const double t = std::isnan(tol) ? (k.hi - k.lo) / 25 : tol;
    tc::BracketSearch search(k.lo, k.hi, grid, t, max_points);
    const double w = (k.hi - k.lo) / (grid - 1);  // grid spacing: the local model's reach
    std::vector<tc::CalibrationPoint> points;
    std::vector<double> point_f;
    std::string stop_reason;
    while (!search.done()) {
      const std::vector<double> xs = search.next();
      const auto by_value = run_values(k, fixed, xs, false);
      std::vector<double> f;
      for (std::size_t v = 0; v < xs.size(); ++v) {
        tc::CalibrationPoint p;
        p.x = xs[v];
        for (const CalRun* r : by_value[v])
          if (r->evaluated) p.seeds.push_back(r->states);
        const tc::CurveStates m = mean_states(by_value[v]);
        const double fv = p.seeds.empty() ? INFINITY : tc::calibration_objective(m, lab_states, obj);
        f.push_back(fv);
        points.push_back(p);
        point_f.push_back(fv);
        std::fprintf(stderr, "%s = %s: objective %.3g deg (%zu of %d seeds ran)\n", k.key.c_str(),
                     k.text(xs[v]).c_str(), fv, p.seeds.size(), seeds);
      }
      const bool was_grid = search.evaluations() == 0;
      search.tell(f);
      // Out of reach: the best grid value is an end of the range and the DEM's phi there is
      // still on the same side of the lab's as at its neighbour, by more than the seed
      // scatter: narrowing towards the end would only confirm it.
      if (was_grid && search.best_at_bound() && xs.size() >= 2) {
        const bool top = search.best_x() == k.hi;
        const tc::CalibrationPoint& b = points[top ? points.size() - 1 : points.size() - xs.size()];
        const tc::CalibrationPoint& n = points[top ? points.size() - 2 : points.size() - xs.size() + 1];
        auto values = [](const tc::CalibrationPoint& p, bool peak) {
          std::vector<double> v;
          for (const auto& s : p.seeds) v.push_back(peak ? s.states.peak.phi : s.states.critical.phi);
          return v;
        };
        bool out_of_reach = true;
        for (bool peak : {true, false}) {
          if (peak ? !obj.peak : !obj.critical) continue;
          const double target = peak ? lab_states.states.peak.phi : lab_states.states.critical.phi;
          const double vb = mean(values(b, peak)), vn = mean(values(n, peak));
          const double s = std::isfinite(stdev(values(b, peak))) ? stdev(values(b, peak)) : 0.0;
          out_of_reach = out_of_reach && (target - vb) * (target - vn) > 0 && std::abs(target - vb) > 2 * s &&
                         std::abs(target - vb) < std::abs(target - vn);
        }
        if (obj.dilatancy) out_of_reach = false;  // the slope may still turn: keep searching
        if (out_of_reach) {
          stop_reason = "the lab's phi lies beyond the " + std::string(top ? "upper" : "lower") +
                        " end of the range (" + k.text(search.best_x()) + ")";
          search.stop();
        }
      }
      // Values closer than two standard errors of the calibrated value (seed mean) cannot be
      // told apart by their objective: narrowing further only spends runs.
      if (!search.done() && seeds > 1) {
        tc::CalibrationFit f;
        std::string e;
        local_model(points, search, w, lab_states, obj, k, f, e);
        if (e.empty() && std::isfinite(f.x_stderr) && search.bracket_hi() - search.bracket_lo() < 2 * f.x_stderr) {
          stop_reason = "the bracket [" + k.text(search.bracket_lo()) + ", " + k.text(search.bracket_hi()) +
                        "] is narrower than two standard errors of the value (" + fmt("%.2g", 2 * f.x_stderr) + ")";
          search.stop();
        }
      }
    }
    tc::CalibrationFit fit;
    std::string fit_error;
    const std::vector<tc::CalibrationPoint> near = local_model(points, search, w, lab_states, obj, k, fit, fit_error);
    const double best = fit.x;
    md << "## " << k.key << " in [" << k.text(k.lo) << ", " << k.text(k.hi) << "]\n\n"
       << "| value | phi peak [deg] | phi cs [deg] | eps_v slope | objective [deg] | seeds "
          "|\n|---|---|---|---|---|---|\n";
    std::vector<std::size_t> order(points.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return points[a].x < points[b].x; });
    Figure fig;
    fig.name = "calibration_" + k.key;
    fig.title =
        "Calibration of " + k.key + " against " + lt.name + " - " + std::filesystem::path(scene).stem().string();
    fig.xlabel = k.key + (k.unit.empty() ? "" : " [" + k.unit + "]");
    fig.ylabel = "objective: RMS difference of the matched phi [deg]";
    fig.lower_ylabel = "phi [deg] (DEM: mean over the seeds)";
    Series each{"objective of each seed", {}, {}, false, "points pointtype 6 pointsize 1.5"};
    Series meanf{"objective of the seed mean", {}, {}, false, "linespoints pointtype 7 pointsize 1.5"};
    Series pk{"DEM peak phi", {}, {}, false, "linespoints pointtype 7"},
        cs{"DEM critical-state phi", {}, {}, false, "linespoints pointtype 5"};
    pk.panel = cs.panel = 1;
    pk.color = "#d62728";
    cs.color = "#ff7f0e";
    for (std::size_t i : order) {
      const auto& p = points[i];
      std::vector<double> a, b, c;
      for (const auto& s : p.seeds) {
        a.push_back(s.states.peak.phi * kDeg);
        b.push_back(s.states.critical.phi * kDeg);
        c.push_back(s.eps_v_slope);
        each.x.push_back(p.x);
        each.y.push_back(tc::calibration_objective(s, lab_states, obj));
      }
      meanf.x.push_back(p.x);
      meanf.y.push_back(point_f[i]);
      pk.x.push_back(p.x);
      pk.y.push_back(mean(a));
      cs.x.push_back(p.x);
      cs.y.push_back(mean(b));
      md << "| " << k.text(p.x) << " | " << fmt("%.2f", mean(a)) << " +- " << fmt("%.2f", stdev(a)) << " | "
         << fmt("%.2f", mean(b)) << " +- " << fmt("%.2f", stdev(b)) << " | " << fmt("%.3f", mean(c)) << " | "
         << fmt("%.3g", point_f[i]) << " | " << p.seeds.size() << " |\n";
    }
    Series lpk{"lab peak phi",
               {k.lo, k.hi},
               {lab_states.states.peak.phi * kDeg, lab_states.states.peak.phi * kDeg},
               false,
               "dashed"};
    Series lcs{"lab critical-state phi",
               {k.lo, k.hi},
               {lab_states.states.critical.phi * kDeg, lab_states.states.critical.phi * kDeg},
               false,
               "dotted"};
    lpk.panel = lcs.panel = 1;
    lpk.color = "#1f77b4";
    lcs.color = "#2ca02c";
    Series at{"calibrated value", {best, best}, {}, false, "lines dashtype 3"};
    double top = 0;
    for (double v : meanf.y)
      if (std::isfinite(v)) top = std::max(top, v);
    at.y = {0, top};
    at.color = "#000000";
    fig.series = {each, meanf, at, pk, cs, lpk, lcs};
    render(fig, dir);
    md << "\n";
    if (!stop_reason.empty()) md << "Search stopped: " << stop_reason << ".\n";
    if (!fit_error.empty()) {
      md << "No local model (" << fit_error << "): the best value tried is reported, without an uncertainty.\n";
    } else {
      md << "**" << k.key << " = " << k.text(fit.x) << " +- " << fmt("%.2g", fit.x_scatter)
         << "** (one sample's scatter, from the seeds' phi scatter over the model's slope; +- "
         << fmt("%.2g", fit.x_stderr) << " for the mean of " << seeds << " seeds). Local linear model over "
         << near.size() << " values: d phi_peak / d x = " << fmt("%.3g", fit.dphi_peak_dx * kDeg)
         << " deg, d phi_cs / d x = " << fmt("%.3g", fit.dphi_cs_dx * kDeg) << " deg; seed scatter of phi: peak "
         << fmt("%.2f", fit.phi_peak_scatter * kDeg) << " deg, critical state "
         << fmt("%.2f", fit.phi_cs_scatter * kDeg) << " deg.";
      if (fit.clamped)
        md << " The model meets the lab at " << k.text(fit.x_unclamped)
           << ", outside the range: the lab's phi is out of reach "
           << "of this scene within it (model at the end: peak " << fmt("%.2f", fit.phi_peak_at_x * kDeg) << ", cs "
           << fmt("%.2f", fit.phi_cs_at_x * kDeg) << " deg).";
      md << "\n";
    }
    md << "\n";
    std::fprintf(stderr, "%s = %s +- %.2g (%s)\n", k.key.c_str(), k.text(best).c_str(), fit.x_scatter,
                 fit.clamped ? "at the end of the range: the lab's phi is out of reach" : "calibrated");
    fixed.push_back(k.key + "=" + k.text(best));
  }
  // The scene at the calibrated values, compared with the lab.
  if (!no_verify) {
    const KeyRange& last = keys.back();
    std::vector<std::string> earlier(fixed.begin(), fixed.end() - 1);
    double x = NAN;
    {
      const std::string& f = fixed.back();
      x = std::strtod(f.substr(f.find('=') + 1).c_str(), nullptr);
    }
    const auto by_value = run_values(last, earlier, {x}, true);
    std::vector<double> a, b;
    bool tried = false;  // the calibrated value is one the search ran: its runs serve
    for (const CalRun* r : by_value[0]) {
      tried = tried || !r->verification;
      if (!r->evaluated) continue;
      a.push_back(r->states.states.peak.phi * kDeg);
      b.push_back(r->states.states.critical.phi * kDeg);
      AnalysedRun ar = load_analysed_run(run_path(dir, r->index));
      ar.name += " seed " + std::to_string(r->seed);
      verified.push_back(dem_curve_set(ar));
    }
    const double s_lab = lab_states.phi_cs_spread * kDeg;
    const double dpk = mean(a) - lab_states.states.peak.phi * kDeg,
                 dcs = mean(b) - lab_states.states.critical.phi * kDeg;
    auto within = [](double d, double s) { return std::abs(d) <= s ? "within" : "outside"; };
    const double spk = std::isfinite(stdev(a)) ? stdev(a) : 0.0, scs = std::isfinite(stdev(b)) ? stdev(b) : 0.0;
    md << "## The scene at the calibrated value" << (fixed.size() > 1 ? "s" : "") << "\n\n";
    for (const auto& f : fixed) md << "- `" << f << "`\n";
    md << "\nPeak phi " << fmt("%.2f", mean(a)) << " +- " << fmt("%.2f", spk) << " deg (lab "
       << fmt("%.2f", lab_states.states.peak.phi * kDeg) << ": " << fmt("%+.2f", dpk) << ", "
       << within(dpk, std::hypot(spk, s_lab)) << " the combined scatter " << fmt("%.2f", std::hypot(spk, s_lab))
       << "), critical-state phi " << fmt("%.2f", mean(b)) << " +- " << fmt("%.2f", scs) << " deg (lab "
       << fmt("%.2f", lab_states.states.critical.phi * kDeg) << ": " << fmt("%+.2f", dcs) << ", "
       << within(dcs, std::hypot(scs, s_lab)) << " " << fmt("%.2f", std::hypot(scs, s_lab)) << "). Scatter: DEM over "
       << a.size() << " seeds" << (tried ? " (the search's own runs at this value)" : "")
       << "; lab: the spread of phi over its critical-state window (one test "
       << "has no other measure of its scatter). Figures: `figures/`.\n\n";
    LabFigureOptions fo;
    fo.prefix = "calibrated";
    fo.normalise_q = keep_pressure && tc::cell_pressures_differ(base.confining_pressure, lab_desc.cell_pressure);
    fo.eps_max = eps_max;
    fo.states = so;
    lab_figures({lab_set}, verified, fo, dir / "figures");
  }
  // Cost and the table of every run.
  double wall = 0, wall_kept = 0;
  std::size_t ran = 0, kept = 0;
  Table t;
  Column &idx = t.add("run", "1"), &x = t.add("value", "1"), &seed = t.add("seed", "1"),
         &ver = t.add("verification", "1"), &pkc = t.add("phi_peak", "deg"), &csc = t.add("phi_cs", "deg"),
         &slc = t.add("eps_v_slope", "1"), &ob = t.add("objective", "deg"), &wt = t.add("wall_time", "s"),
         &ok = t.add("ok", "1");
  for (const auto& r : all) {
    idx.values.push_back(static_cast<double>(r->index));
    x.values.push_back(r->x);
    seed.values.push_back(static_cast<double>(r->seed));
    ver.values.push_back(r->verification ? 1 : 0);
    pkc.values.push_back(r->evaluated ? r->states.states.peak.phi * kDeg : NAN);
    csc.values.push_back(r->evaluated ? r->states.states.critical.phi * kDeg : NAN);
    slc.values.push_back(r->evaluated ? r->states.eps_v_slope : NAN);
    ob.values.push_back(r->evaluated ? tc::calibration_objective(r->states, lab_states, obj) : NAN);
    wt.values.push_back(r->wall_seconds);
    ok.values.push_back(r->evaluated ? 1 : 0);
    if (r->reused) {
      ++kept;
      wall_kept += r->wall_seconds;
    } else {
      ++ran;
    }
    wall += r->wall_seconds;
  }
  t.write_csv(dir / "calibration.csv");
  md << "## Cost\n\n"
     << all.size() << " runs (" << ran << " run now, " << kept << " kept from an earlier calibration), "
     << fmt("%.0f", wall) << " s of run time (" << fmt("%.0f", wall_kept) << " s of it by the kept runs), "
     << fmt("%.0f", since()) << " s wall clock now with --jobs " << jobs
     << ". Every run is listed in `calibration.csv` (keys in the order of --vary; `verification` = the run at the "
     << "calibrated value).\n";
  {
    std::ofstream o(dir / "calibration.md");
    o << md.str();
  }
  std::cout << md.str() << "\n" << (dir / "calibration.md").string() << "\n";
  return 0;
}

}  // namespace tx::cli
