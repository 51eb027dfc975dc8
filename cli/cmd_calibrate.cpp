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
std::vector<tc::CalibrationPoint> local_model(const std::vector<tc::CalibrationPoint>& points, double best_x,
                                              double spacing, const tc::CurveStates& lab,
                                              const tc::ObjectiveOptions& obj, const KeyRange& k,
                                              tc::CalibrationFit& fit, std::string& error) {
  std::vector<tc::CalibrationPoint> near;
  for (const auto& p : points)
    if (std::abs(p.x - best_x) <= spacing * (1 + 1e-9) && !p.seeds.empty()) near.push_back(p);
  try {
    fit = tc::fit_calibration(near, lab, obj, k.lo, k.hi);
  } catch (const InputError& e) {
    error = e.what();
    fit.x = best_x;
  }
  return near;
}

/// The command line of `triaxkit calibrate`.
struct CalibrateArgs {
  std::string scene, out = "calibration", match = "peak,cs";
  std::vector<std::string> vary, sets;
  LabArgs lab;
  std::string mem_e, mem_t, mem_nu = "0.5";
  int jobs = 1, seeds = 2, grid = 3, max_points = 8;
  double tol = NAN, weight = 10, cs_window = 0.05;
  bool resume = false, keep_pressure = false, no_verify = false;
};

/// Parses the options; false when only the help was asked for.
bool parse_calibrate_args(const Args& args, CalibrateArgs& a) {
  po::options_description opts("calibrate options");
  opts.add_options()("scene", po::value(&a.scene), "scene file")("out,o", po::value(&a.out)->default_value(a.out),
                                                                 "output folder")(
      "vary", po::value(&a.vary)->composing(),
      "key=lo:hi: a scene key and its range (repeatable: the keys are calibrated one after the other)")(
      "set", po::value(&a.sets)->composing(), "override a scene key for every run")(
      "jobs,j", po::value(&a.jobs)->default_value(1),
      "runs at a time; above 1 each run is a single-threaded child process")(
      "seeds", po::value(&a.seeds)->default_value(2),
      "samples (seeds) per value: their mean is matched, their scatter gives the value's uncertainty")(
      "grid", po::value(&a.grid)->default_value(3), "values of the first, bracketing pass over the range")(
      "tol", po::value(&a.tol), "stop when the bracket is narrower than this (default: range / 25)")(
      "max-points", po::value(&a.max_points)->default_value(8), "most values tried per key (grid included)")(
      "match", po::value(&a.match)->default_value(a.match),
      "what to match: peak, cs (critical state), dilatancy; comma separated")(
      "dilatancy-weight", po::value(&a.weight)->default_value(10), "degrees per unit difference of the eps_v slope")(
      "cs-window", po::value(&a.cs_window)->default_value(0.05, "0.05"),
      "critical state: mean over the last CS_WINDOW of eps_a")(
      "membrane-E", po::value(&a.mem_e),
      "lab membrane E_m: match the lab's thin-shell corrected phi (else as measured)")(
      "membrane-t", po::value(&a.mem_t), "lab membrane thickness t_m")(
      "membrane-nu", po::value(&a.mem_nu)->default_value("0.5"), "lab membrane Poisson ratio")(
      "keep-pressure", po::bool_switch(&a.keep_pressure), "run at the scene's confining pressure, not the lab's")(
      "no-verify", po::bool_switch(&a.no_verify), "do not run the scene again at the calibrated value")(
      "resume", po::bool_switch(&a.resume),
      "keep the complete runs an earlier calibration of the same scene left in the folder, continue its interrupted "
      "ones");
  add_lab_options(opts, a.lab);
  po::positional_options_description pos;
  pos.add("scene", 1);
  po::variables_map vm;
  return parse_options(
      "calibrate", args, opts, pos, vm, "<scene.toml> --lab FILE [mapping] --vary key=lo:hi [-o folder]",
      "  triaxkit calibrate sample_data/scenes/default_sand.toml -o calibration --jobs 2 \\\n"
      "    --lab sample_data/lab/CD_100kPa.csv --no-header --axial 1:mm --load 2:kN --volume 3:cm3 \\\n"
      "    --volume-sign expansion --cell 100kPa --height 200mm --diameter 100mm \\\n"
      "    --vary materials.grain_grain.friction=0.1:0.6\n");
}

tc::ObjectiveOptions parse_match(const std::string& match, double weight) {
  tc::ObjectiveOptions obj;
  obj.peak = obj.critical = false;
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
  obj.dilatancy_weight_deg = weight;
  return obj;
}

/// What one key's search tried and why it stopped.
struct KeySearch {
  double spacing = 0;   // of the grid: the local model's reach
  double best_x = NAN;  // the search's best value
  std::vector<tc::CalibrationPoint> points;
  std::vector<double> point_f;  // objective of each point's seed mean
  std::string stop_reason;
};

/// One calibration: the lab's targets, the scene, every run so far and the report being written.
class Calibration {
 public:
  Calibration(CalibrateArgs& a, const tc::ObjectiveOptions& obj, const std::vector<KeyRange>& keys)
      : a_(a),
        obj_(obj),
        lt_(read_lab(a.lab)),
        lab_set_(load_lab_set(a, lt_, me_, mt_)),
        lab_curves_(lab_set_.corrected.empty() ? lab_set_.measured : lab_set_.corrected.front().second),
        lab_kind_(lab_set_.corrected.empty() ? "as measured" : "thin-shell corrected"),
        lab_desc_(tc::describe_lab(lt_, me_, mt_)),
        base_(load_base_scene(a, lab_desc_, keys)),
        so_{a.cs_window},
        eps_max_(std::min(lab_desc_.eps_a_max, base_.target_axial_strain)),
        lab_states_(tc::states_up_to(lab_curves_, eps_max_, so_)),
        dir_(a.out) {}

  int run(const std::vector<KeyRange>& keys);

 private:
  static LabCurveSet load_lab_set(const CalibrateArgs& a, const tc::LabTest& lt, double& me, double& mt);
  static sim::Scene load_base_scene(CalibrateArgs& a, const tc::TestDescription& lab_desc,
                                    const std::vector<KeyRange>& keys);
  std::vector<std::vector<const CalRun*>> run_values(const KeyRange& k, const std::vector<std::string>& fixed,
                                                     const std::vector<double>& xs, bool verify);
  void evaluate(CalRun& r);
  void write_intro();
  KeySearch search_key(const KeyRange& k, const std::vector<std::string>& fixed);
  bool out_of_reach(const KeyRange& k, const tc::BracketSearch& search, const KeySearch& s, std::size_t n_new) const;
  std::string report_key(const KeyRange& k, const KeySearch& s);
  void key_figure(const KeyRange& k, const KeySearch& s, const std::vector<std::size_t>& order, double best) const;
  void verify(const std::vector<KeyRange>& keys, const std::vector<std::string>& fixed);
  void write_cost();
  double since() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

  CalibrateArgs& a_;
  const tc::ObjectiveOptions obj_;
  const tc::LabTest lt_;
  double me_ = NAN, mt_ = NAN;  // lab membrane E_m and t_m (NaN: as measured)
  const LabCurveSet lab_set_;
  const tc::TestCurves& lab_curves_;
  const std::string lab_kind_;
  const tc::TestDescription lab_desc_;
  const sim::Scene base_;
  const tc::StateOptions so_;
  const double eps_max_;
  const tc::CurveStates lab_states_;
  const std::filesystem::path dir_;
  std::vector<std::unique_ptr<CalRun>> all_;
  std::chrono::steady_clock::time_point t0_;
  bool warned_ = false;
  std::ostringstream md_;
};

LabCurveSet Calibration::load_lab_set(const CalibrateArgs& a, const tc::LabTest& lt, double& me, double& mt) {
  if (!a.mem_e.empty() || !a.mem_t.empty()) {
    if (a.mem_e.empty() || a.mem_t.empty())
      throw InputError("--membrane-E", "--membrane-E and --membrane-t go together");
    me = parse_quantity(a.mem_e, Dim::pressure, "--membrane-E", true);
    mt = parse_quantity(a.mem_t, Dim::length, "--membrane-t", true);
  }
  return lab_curve_set(lt, me, mt, parse_quantity(a.mem_nu, Dim::dimensionless, "--membrane-nu"));
}

/// The scene with the common --set list (the lab's cell pressure added unless --keep-pressure);
/// a bad scene or key (also a key to vary) fails here, before the first run.
sim::Scene Calibration::load_base_scene(CalibrateArgs& a, const tc::TestDescription& lab_desc,
                                        const std::vector<KeyRange>& keys) {
  if (!a.keep_pressure) {
    a.sets.push_back("loading.confining_pressure=" + fmt("%.6g", lab_desc.cell_pressure / 1e3) + "kPa");
    std::cerr << "note: the scene runs at the lab's cell pressure, " << fmt("%.4g", lab_desc.cell_pressure / 1e3)
              << " kPa (--keep-pressure for the scene's own)\n";
  }
  sim::Scene base = sim::load_scene(a.scene, a.sets);
  for (const auto& k : keys)
    (void)sim::load_scene(a.scene, [&] {
      auto s = a.sets;
      s.push_back(k.key + "=" + k.text(k.lo));
      return s;
    }());
  return base;
}

int Calibration::run(const std::vector<KeyRange>& keys) {
  std::fprintf(stderr,
               "lab %s (%s): peak phi %.2f deg at eps_a %.3g %%, critical state phi %.2f deg (+- %.2f over the "
               "window), eps_v slope %.3f, within eps_a <= %.3g %%\n",
               lt_.name.c_str(), lab_kind_.c_str(), lab_states_.states.peak.phi * kDeg,
               100 * lab_states_.states.peak.eps_a, lab_states_.states.critical.phi * kDeg,
               lab_states_.phi_cs_spread * kDeg, lab_states_.eps_v_slope, 100 * eps_max_);
  check_output_dir(dir_, "-o");  // an existing file or a read-only folder: exit 2, one line
  std::filesystem::create_directories(dir_);
  t0_ = std::chrono::steady_clock::now();
  write_intro();
  std::vector<std::string> fixed;  // calibrated keys, for the later ones
  for (const KeyRange& k : keys) {
    const KeySearch s = search_key(k, fixed);
    fixed.push_back(k.key + "=" + report_key(k, s));
  }
  if (!a_.no_verify) verify(keys, fixed);  // the scene at the calibrated values, compared with the lab
  write_cost();
  return 0;
}

/// Runs the scene at these values of `key` (each with every seed) and evaluates them.
std::vector<std::vector<const CalRun*>> Calibration::run_values(const KeyRange& k,
                                                                const std::vector<std::string>& fixed,
                                                                const std::vector<double>& xs, bool verify) {
  std::vector<SceneRun*> batch;
  std::vector<std::vector<const CalRun*>> by_value(xs.size());
  for (std::size_t v = 0; v < xs.size(); ++v)
    for (int s = 0; s < a_.seeds; ++s) {
      auto r = std::make_unique<CalRun>();
      r->key = k.key;
      r->x = xs[v];
      r->seed = base_.seed + static_cast<std::uint64_t>(s);
      r->verification = verify;
      r->sets = fixed;
      r->sets.push_back(k.key + "=" + k.text(xs[v]));
      r->sets.push_back("seed=" + std::to_string(r->seed));
      // the same scene run before (e.g. the calibrated value at an end of the range): its result
      const auto same = std::find_if(all_.begin(), all_.end(), [&](const auto& o) { return o->sets == r->sets; });
      if (same != all_.end()) {
        by_value[v].push_back(same->get());
        continue;
      }
      r->index = all_.size();
      by_value[v].push_back(r.get());
      batch.push_back(r.get());
      all_.push_back(std::move(r));
    }
  run_scenes(a_.scene, a_.sets, batch, dir_, a_.jobs, a_.resume, [&](SceneRun& done) {
    CalRun& r = static_cast<CalRun&>(done);
    if (r.status == "ok") evaluate(r);
    if (!r.note.empty()) std::fprintf(stderr, "[run %zu] note: %s\n", r.index, r.note.c_str());
    std::fprintf(stderr,
                 "[run %zu] %s = %s, seed %llu: %.0f s, %s%s; phi peak %.2f, cs %.2f deg (calibration so far %.0f s)\n",
                 r.index, r.key.c_str(), k.text(r.x).c_str(), static_cast<unsigned long long>(r.seed), r.wall_seconds,
                 r.status.c_str(),
                 r.reused      ? " (kept from the earlier calibration)"
                 : r.continued ? " (continued an interrupted run: the time of the continuation)"
                               : "",
                 r.evaluated ? r.states.states.peak.phi * kDeg : NAN,
                 r.evaluated ? r.states.states.critical.phi * kDeg : NAN, since());
  });
  return by_value;
}

/// The states of a finished run; the lab checked against the first one.
void Calibration::evaluate(CalRun& r) {
  try {
    const AnalysedRun a = load_analysed_run(run_path(dir_, r.index));
    const DemCurveSet d = dem_curve_set(a);
    const tc::TestCurves& c = d.internal.eps_a.empty() ? d.lab_like : d.internal;
    r.states = tc::states_up_to(c, eps_max_, so_);
    r.evaluated = true;
    if (!warned_) {  // the lab against the scene, once (the cell pressure is the lab's by construction)
      warned_ = true;
      for (const auto& w : tc::check_consistency(lab_desc_, tc::describe_run(a.name, a.meta, d.lab_like)))
        std::cerr << "warning: " << w.message << "\n";
    }
  } catch (const InputError& e) {
    r.status = std::string("not analysable: ") + e.what();
  }
}

void Calibration::write_intro() {
  md_ << "# Calibration of " << std::filesystem::path(a_.scene).filename().string() << " against " << lt_.name << "\n\n"
      << "Lab (" << lab_kind_ << ", eps_a <= " << fmt("%.3g", 100 * eps_max_) << " %): peak phi "
      << fmt("%.2f", lab_states_.states.peak.phi * kDeg) << " deg at eps_a "
      << fmt("%.3g", 100 * lab_states_.states.peak.eps_a) << " %, critical state phi "
      << fmt("%.2f", lab_states_.states.critical.phi * kDeg) << " deg (spread over the window "
      << fmt("%.2f", lab_states_.phi_cs_spread * kDeg) << " deg), eps_v slope " << fmt("%.3f", lab_states_.eps_v_slope)
      << ". Matched: " << a_.match << "; " << a_.seeds << " seed" << (a_.seeds > 1 ? "s" : "")
      << " per value; DEM phi from the "
      << "internal (Love-Weber) stresses; the scene at "
      << fmt("%.4g", (a_.keep_pressure ? base_.confining_pressure : lab_desc_.cell_pressure) / 1e3) << " kPa.\n\n";
}

/// The bracketing search over one key's range, the later keys with the earlier ones `fixed`.
KeySearch Calibration::search_key(const KeyRange& k, const std::vector<std::string>& fixed) {
  const double t = std::isnan(a_.tol) ? (k.hi - k.lo) / 25 : a_.tol;
  tc::BracketSearch search(k.lo, k.hi, a_.grid, t, a_.max_points);
  KeySearch s;
  s.spacing = (k.hi - k.lo) / (a_.grid - 1);  // grid spacing: the local model's reach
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
      const double fv = p.seeds.empty() ? INFINITY : tc::calibration_objective(m, lab_states_, obj_);
      f.push_back(fv);
      s.points.push_back(p);
      s.point_f.push_back(fv);
      std::fprintf(stderr, "%s = %s: objective %.3g deg (%zu of %d seeds ran)\n", k.key.c_str(), k.text(xs[v]).c_str(),
                   fv, p.seeds.size(), a_.seeds);
    }
    const bool was_grid = search.evaluations() == 0;
    search.tell(f);
    if (was_grid && search.best_at_bound() && xs.size() >= 2 && out_of_reach(k, search, s, xs.size())) {
      s.stop_reason = "the lab's phi lies beyond the " + std::string(search.best_x() == k.hi ? "upper" : "lower") +
                      " end of the range (" + k.text(search.best_x()) + ")";
      search.stop();
    }
    // Values closer than two standard errors of the calibrated value (seed mean) cannot be
    // told apart by their objective: narrowing further only spends runs.
    if (!search.done() && a_.seeds > 1) {
      tc::CalibrationFit fit;
      std::string e;
      local_model(s.points, search.best_x(), s.spacing, lab_states_, obj_, k, fit, e);
      if (e.empty() && std::isfinite(fit.x_stderr) && search.bracket_hi() - search.bracket_lo() < 2 * fit.x_stderr) {
        s.stop_reason = "the bracket [" + k.text(search.bracket_lo()) + ", " + k.text(search.bracket_hi()) +
                        "] is narrower than two standard errors of the value (" + fmt("%.2g", 2 * fit.x_stderr) + ")";
        search.stop();
      }
    }
  }
  s.best_x = search.best_x();
  return s;
}

/// Out of reach: the best grid value is an end of the range and the DEM's phi there is still on
/// the same side of the lab's as at its neighbour, by more than the seed scatter: narrowing
/// towards the end would only confirm it. `n_new`: the values of the grid just told.
bool Calibration::out_of_reach(const KeyRange& k, const tc::BracketSearch& search, const KeySearch& s,
                               std::size_t n_new) const {
  const auto& points = s.points;
  const bool top = search.best_x() == k.hi;
  const tc::CalibrationPoint& b = points[top ? points.size() - 1 : points.size() - n_new];
  const tc::CalibrationPoint& n = points[top ? points.size() - 2 : points.size() - n_new + 1];
  auto values = [](const tc::CalibrationPoint& p, bool peak) {
    std::vector<double> v;
    for (const auto& st : p.seeds) v.push_back(peak ? st.states.peak.phi : st.states.critical.phi);
    return v;
  };
  bool out = true;
  for (bool peak : {true, false}) {
    if (peak ? !obj_.peak : !obj_.critical) continue;
    const double target = peak ? lab_states_.states.peak.phi : lab_states_.states.critical.phi;
    const double vb = mean(values(b, peak)), vn = mean(values(n, peak));
    const double sd = std::isfinite(stdev(values(b, peak))) ? stdev(values(b, peak)) : 0.0;
    out = out && (target - vb) * (target - vn) > 0 && std::abs(target - vb) > 2 * sd &&
          std::abs(target - vb) < std::abs(target - vn);
  }
  if (obj_.dilatancy) out = false;  // the slope may still turn: keep searching
  return out;
}

/// The key's section of the report (its table, figure and calibrated value); returns the value's text.
std::string Calibration::report_key(const KeyRange& k, const KeySearch& s) {
  const auto& points = s.points;
  tc::CalibrationFit fit;
  std::string fit_error;
  const std::vector<tc::CalibrationPoint> near =
      local_model(points, s.best_x, s.spacing, lab_states_, obj_, k, fit, fit_error);
  const double best = fit.x;
  md_ << "## " << k.key << " in [" << k.text(k.lo) << ", " << k.text(k.hi) << "]\n\n"
      << "| value | phi peak [deg] | phi cs [deg] | eps_v slope | objective [deg] | seeds "
         "|\n|---|---|---|---|---|---|\n";
  std::vector<std::size_t> order(points.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return points[a].x < points[b].x; });
  for (std::size_t i : order) {
    const auto& p = points[i];
    std::vector<double> a, b, c;
    for (const auto& st : p.seeds) {
      a.push_back(st.states.peak.phi * kDeg);
      b.push_back(st.states.critical.phi * kDeg);
      c.push_back(st.eps_v_slope);
    }
    md_ << "| " << k.text(p.x) << " | " << fmt("%.2f", mean(a)) << " +- " << fmt("%.2f", stdev(a)) << " | "
        << fmt("%.2f", mean(b)) << " +- " << fmt("%.2f", stdev(b)) << " | " << fmt("%.3f", mean(c)) << " | "
        << fmt("%.3g", s.point_f[i]) << " | " << p.seeds.size() << " |\n";
  }
  key_figure(k, s, order, best);
  md_ << "\n";
  if (!s.stop_reason.empty()) md_ << "Search stopped: " << s.stop_reason << ".\n";
  if (!fit_error.empty()) {
    md_ << "No local model (" << fit_error << "): the best value tried is reported, without an uncertainty.\n";
  } else {
    md_ << "**" << k.key << " = " << k.text(fit.x) << " +- " << fmt("%.2g", fit.x_scatter)
        << "** (one sample's scatter, from the seeds' phi scatter over the model's slope; +- "
        << fmt("%.2g", fit.x_stderr) << " for the mean of " << a_.seeds << " seeds). Local linear model over "
        << near.size() << " values: d phi_peak / d x = " << fmt("%.3g", fit.dphi_peak_dx * kDeg)
        << " deg, d phi_cs / d x = " << fmt("%.3g", fit.dphi_cs_dx * kDeg) << " deg; seed scatter of phi: peak "
        << fmt("%.2f", fit.phi_peak_scatter * kDeg) << " deg, critical state " << fmt("%.2f", fit.phi_cs_scatter * kDeg)
        << " deg.";
    if (fit.clamped)
      md_ << " The model meets the lab at " << k.text(fit.x_unclamped)
          << ", outside the range: the lab's phi is out of reach "
          << "of this scene within it (model at the end: peak " << fmt("%.2f", fit.phi_peak_at_x * kDeg) << ", cs "
          << fmt("%.2f", fit.phi_cs_at_x * kDeg) << " deg).";
    md_ << "\n";
  }
  md_ << "\n";
  std::fprintf(stderr, "%s = %s +- %.2g (%s)\n", k.key.c_str(), k.text(best).c_str(), fit.x_scatter,
               fit.clamped ? "at the end of the range: the lab's phi is out of reach" : "calibrated");
  return k.text(best);
}

/// The objective and phi against the key's value, with the lab's phi and the calibrated value.
void Calibration::key_figure(const KeyRange& k, const KeySearch& s, const std::vector<std::size_t>& order,
                             double best) const {
  Figure fig;
  fig.name = "calibration_" + k.key;
  fig.title =
      "Calibration of " + k.key + " against " + lt_.name + " - " + std::filesystem::path(a_.scene).stem().string();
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
    const auto& p = s.points[i];
    std::vector<double> a, b;
    for (const auto& st : p.seeds) {
      a.push_back(st.states.peak.phi * kDeg);
      b.push_back(st.states.critical.phi * kDeg);
      each.x.push_back(p.x);
      each.y.push_back(tc::calibration_objective(st, lab_states_, obj_));
    }
    meanf.x.push_back(p.x);
    meanf.y.push_back(s.point_f[i]);
    pk.x.push_back(p.x);
    pk.y.push_back(mean(a));
    cs.x.push_back(p.x);
    cs.y.push_back(mean(b));
  }
  const double lab_pk = lab_states_.states.peak.phi * kDeg, lab_cs = lab_states_.states.critical.phi * kDeg;
  Series lpk{"lab peak phi", {k.lo, k.hi}, {lab_pk, lab_pk}, false, "dashed"};
  Series lcs{"lab critical-state phi", {k.lo, k.hi}, {lab_cs, lab_cs}, false, "dotted"};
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
  render(fig, dir_);
}

/// The scene at the calibrated values (the last key's value run again unless the search ran
/// it), compared with the lab in the report and in figures/.
void Calibration::verify(const std::vector<KeyRange>& keys, const std::vector<std::string>& fixed) {
  const KeyRange& last = keys.back();
  std::vector<std::string> earlier(fixed.begin(), fixed.end() - 1);
  double x = NAN;
  {
    const std::string& f = fixed.back();
    x = std::strtod(f.substr(f.find('=') + 1).c_str(), nullptr);
  }
  const auto by_value = run_values(last, earlier, {x}, true);
  std::vector<double> a, b;
  std::vector<DemCurveSet> verified;
  bool tried = false;  // the calibrated value is one the search ran: its runs serve
  for (const CalRun* r : by_value[0]) {
    tried = tried || !r->verification;
    if (!r->evaluated) continue;
    a.push_back(r->states.states.peak.phi * kDeg);
    b.push_back(r->states.states.critical.phi * kDeg);
    AnalysedRun ar = load_analysed_run(run_path(dir_, r->index));
    ar.name += " seed " + std::to_string(r->seed);
    verified.push_back(dem_curve_set(ar));
  }
  const double s_lab = lab_states_.phi_cs_spread * kDeg;
  const double dpk = mean(a) - lab_states_.states.peak.phi * kDeg,
               dcs = mean(b) - lab_states_.states.critical.phi * kDeg;
  auto within = [](double d, double s) { return std::abs(d) <= s ? "within" : "outside"; };
  const double spk = std::isfinite(stdev(a)) ? stdev(a) : 0.0, scs = std::isfinite(stdev(b)) ? stdev(b) : 0.0;
  md_ << "## The scene at the calibrated value" << (fixed.size() > 1 ? "s" : "") << "\n\n";
  for (const auto& f : fixed) md_ << "- `" << f << "`\n";
  md_ << "\nPeak phi " << fmt("%.2f", mean(a)) << " +- " << fmt("%.2f", spk) << " deg (lab "
      << fmt("%.2f", lab_states_.states.peak.phi * kDeg) << ": " << fmt("%+.2f", dpk) << ", "
      << within(dpk, std::hypot(spk, s_lab)) << " the combined scatter " << fmt("%.2f", std::hypot(spk, s_lab))
      << "), critical-state phi " << fmt("%.2f", mean(b)) << " +- " << fmt("%.2f", scs) << " deg (lab "
      << fmt("%.2f", lab_states_.states.critical.phi * kDeg) << ": " << fmt("%+.2f", dcs) << ", "
      << within(dcs, std::hypot(scs, s_lab)) << " " << fmt("%.2f", std::hypot(scs, s_lab)) << "). Scatter: DEM over "
      << a.size() << " seeds" << (tried ? " (the search's own runs at this value)" : "")
      << "; lab: the spread of phi over its critical-state window (one test "
      << "has no other measure of its scatter). Figures: `figures/`.\n\n";
  LabFigureOptions fo;
  fo.prefix = "calibrated";
  fo.normalise_q = a_.keep_pressure && tc::cell_pressures_differ(base_.confining_pressure, lab_desc_.cell_pressure);
  fo.eps_max = eps_max_;
  fo.states = so_;
  lab_figures({lab_set_}, verified, fo, dir_ / "figures");
}

/// Cost and the table of every run; writes calibration.csv and calibration.md.
void Calibration::write_cost() {
  double wall = 0, wall_kept = 0;
  std::size_t ran = 0, kept = 0;
  Table t;
  Column &idx = t.add("run", "1"), &x = t.add("value", "1"), &seed = t.add("seed", "1"),
         &ver = t.add("verification", "1"), &pkc = t.add("phi_peak", "deg"), &csc = t.add("phi_cs", "deg"),
         &slc = t.add("eps_v_slope", "1"), &ob = t.add("objective", "deg"), &wt = t.add("wall_time", "s"),
         &ok = t.add("ok", "1");
  for (const auto& r : all_) {
    idx.values.push_back(static_cast<double>(r->index));
    x.values.push_back(r->x);
    seed.values.push_back(static_cast<double>(r->seed));
    ver.values.push_back(r->verification ? 1 : 0);
    pkc.values.push_back(r->evaluated ? r->states.states.peak.phi * kDeg : NAN);
    csc.values.push_back(r->evaluated ? r->states.states.critical.phi * kDeg : NAN);
    slc.values.push_back(r->evaluated ? r->states.eps_v_slope : NAN);
    ob.values.push_back(r->evaluated ? tc::calibration_objective(r->states, lab_states_, obj_) : NAN);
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
  t.write_csv(dir_ / "calibration.csv");
  md_ << "## Cost\n\n"
      << all_.size() << " runs (" << ran << " run now, " << kept << " kept from an earlier calibration), "
      << fmt("%.0f", wall) << " s of run time (" << fmt("%.0f", wall_kept) << " s of it by the kept runs), "
      << fmt("%.0f", since()) << " s wall clock now with --jobs " << a_.jobs
      << ". Every run is listed in `calibration.csv` (keys in the order of --vary; `verification` = the run at the "
      << "calibrated value).\n";
  {
    std::ofstream o(dir_ / "calibration.md");
    o << md_.str();
  }
  std::cout << md_.str() << "\n" << (dir_ / "calibration.md").string() << "\n";
}

}  // namespace

int cmd_calibrate(const Args& args) {
  CalibrateArgs a;
  if (!parse_calibrate_args(args, a)) return 0;
  if (a.scene.empty() || a.vary.empty())
    throw InputError("", "triaxkit calibrate: give a scene, --lab and at least one --vary");
  if (a.seeds < 1) throw InputError("--seeds", std::to_string(a.seeds) + ": must be at least 1");
  const tc::ObjectiveOptions obj = parse_match(a.match, a.weight);
  std::vector<KeyRange> keys;
  for (const auto& v : a.vary) keys.push_back(parse_range(v));
  Calibration c(a, obj, keys);  // reads the lab test and loads the scene
  return c.run(keys);
}

}  // namespace tx::cli
