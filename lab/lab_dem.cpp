#include "lab/lab_dem.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/error.hpp"
#include "lab/eq7_fit.hpp"
#include "lab/lab_data.hpp"

namespace tx::corrections {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = 180 / std::numbers::pi;

const std::vector<double>* find(const Table& t, const std::string& name) {
  const Column* c = t.find(name);
  return c ? &c->values : nullptr;
}

bool any_finite(const std::vector<double>* v) {
  return v && std::any_of(v->begin(), v->end(), [](double x) { return std::isfinite(x); });
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
std::string kpa(double pa) { return fmt("%.4g kPa", pa / 1e3); }
std::string mm(double m) { return fmt("%.4g mm", m * 1e3); }
std::string pct(double v) { return fmt("%.3g %%", 100 * v); }

}  // namespace

StressPath lab_like_stress_path(const Table& table, std::vector<std::string>* notes, const std::string& what) {
  auto need = [&](const std::string& name) -> const std::vector<double>& {
    const std::vector<double>* c = find(table, name);
    if (!c) throw InputError(what, "column '" + name + "': not in the table");
    return *c;
  };
  auto note = [&](const std::string& n) {
    if (notes) notes->push_back(n);
  };
  StressPath sp;
  sp.eps_a = need("eps_a");
  sp.eps_v = need("eps_v");
  if (const std::vector<double>* c = find(table, "eps_r")) sp.eps_r = *c;
  sp.sigma_rad = need("sigma_rad_meas");
  const std::vector<double>* g1 = find(table, "sigma_g1_ax");
  if (!any_finite(g1)) {
    g1 = &need("sigma_ax_meas");
    note(what + ": no platen-grain contacts (group 1): the platen stress is sigma_ax_meas (platen forces over V/H)");
  }
  sp.sigma_ax = *g1;
  const std::vector<double>* g4 = find(table, "sigma_g4_ax");
  const std::vector<double>* g5 = find(table, "sigma_g5_ax");
  if (any_finite(g4) && any_finite(g5)) {
    for (std::size_t i = 0; i < sp.sigma_ax.size(); ++i) sp.sigma_ax[i] += (*g4)[i] + (*g5)[i];
  } else {
    note(what + ": no membrane forces (groups 4 and 5): the lab-like axial stress is the platen stress alone");
  }
  return sp;
}

// ------------------------------------------------------------------ consistency

TestDescription describe_lab(const LabTest& t, double membrane_e, double membrane_t) {
  TestDescription d;
  d.name = "lab " + t.name;
  if (t.size() == 0) throw InputError(t.source, "no readings");
  d.cell_pressure = t.cell_pressure.front() - (t.pore_pressure ? (*t.pore_pressure).front() : 0.0);
  d.height = t.height_c;
  d.diameter = t.diameter_c;
  d.eps_a_max = *std::max_element(t.eps_a.begin(), t.eps_a.end());
  double ev_max = 0;
  for (double v : t.eps_v) ev_max = std::max(ev_max, std::abs(v));
  if (ev_max == 0) {
    d.drained = false;
    d.drainage_evidence = t.pore_pressure ? "undrained (pore pressure recorded, eps_v = 0 on every reading)"
                                          : "undrained (eps_v = 0 on every reading: no volume change recorded)";
  } else if (t.pore_pressure && ev_max < 1e-4) {
    d.drained = false;
    d.drainage_evidence = "undrained (pore pressure recorded, |eps_v| < 0.01 %)";
  } else {
    d.drainage_evidence = "drained (eps_v up to " + pct(ev_max) + ")";
  }
  d.membrane_e = membrane_e;
  d.membrane_t = membrane_t;
  return d;
}

TestDescription describe_run(const std::string& name, const RunMeta& meta, const TestCurves& curves) {
  TestDescription d;
  d.name = "DEM " + name;
  d.cell_pressure = meta.confining_pressure > 0 ? meta.confining_pressure : kNaN;
  d.height = meta.initial_height > 0 ? meta.initial_height : kNaN;
  d.diameter = meta.initial_diameter > 0 ? meta.initial_diameter : kNaN;
  double lo = INFINITY, hi = -INFINITY;
  for (double v : curves.eps_v)
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  d.drained = true;  // dry grains: the sample's volume follows the grains
  d.drainage_evidence =
      lo <= hi ? "drained (dry grains; eps_v " + pct(lo) + " to " + pct(hi) + ")" : "drained (dry grains)";
  for (double v : curves.eps_a)
    if (std::isfinite(v)) d.eps_a_max = std::isnan(d.eps_a_max) ? v : std::max(d.eps_a_max, v);
  d.has_membrane = meta.membrane.has_value() || meta.lateral_boundary.find("membrane") != std::string::npos;
  d.lateral_boundary = meta.lateral_boundary.empty() ? "unknown" : meta.lateral_boundary;
  if (meta.membrane) {
    d.membrane_e = meta.membrane->youngs_modulus;
    d.membrane_t = meta.membrane->thickness;
  }
  return d;
}

bool cell_pressures_differ(double a, double b, const ConsistencyTolerances& tol) {
  return std::isfinite(a) && std::isfinite(b) &&
         std::abs(a - b) > tol.cell_pressure * std::max(std::abs(a), std::abs(b));
}

std::vector<ConsistencyWarning> check_consistency(const TestDescription& lab, const TestDescription& dem,
                                                  const ConsistencyTolerances& tol) {
  std::vector<ConsistencyWarning> w;
  const std::string both = lab.name + " vs " + dem.name;
  if (cell_pressures_differ(lab.cell_pressure, dem.cell_pressure, tol))
    w.push_back({"cell pressure", both + ": cell pressure " + kpa(lab.cell_pressure) + " vs " + kpa(dem.cell_pressure) +
                                      ": q cannot agree; q is compared normalised, as q / sigma_3c (phi, q/p and eps_v "
                                      "as they are)"});
  else if (std::isnan(dem.cell_pressure))
    w.push_back(
        {"cell pressure", both + ": cell pressure " + kpa(lab.cell_pressure) +
                              " vs unknown (the run does not record it): the run's q / sigma_3c cannot be formed"});
  if (std::isfinite(lab.diameter) && std::isfinite(dem.diameter)) {
    const double ratio = std::max(lab.diameter, dem.diameter) / std::min(lab.diameter, dem.diameter);
    if (ratio > tol.size)
      w.push_back(
          {"sample size", both + ": sample D x H " + mm(lab.diameter) + " x " + mm(lab.height) + " vs " +
                              mm(dem.diameter) + " x " + mm(dem.height) + " (diameters " + fmt("%.3g", ratio) +
                              "x apart): membrane and end effects differ in size; compare corrected or internal "
                              "stresses"});
    const double sl = lab.height / lab.diameter, sd = dem.height / dem.diameter;
    if (std::isfinite(sl) && std::isfinite(sd) && std::abs(sl - sd) > tol.slenderness * std::max(sl, sd))
      w.push_back({"slenderness", both + ": slenderness H/D " + fmt("%.3g", sl) + " vs " + fmt("%.3g", sd) +
                                      ": end restraint and the shape of the bulge differ; peak and softening are not "
                                      "comparable"});
  } else {
    w.push_back({"sample size", both + ": sample size " + mm(lab.diameter) + " x " + mm(lab.height) +
                                    " vs unknown (the run does not record H0, D0)"});
  }
  if (lab.drained != dem.drained)
    w.push_back({"drainage", both + ": " + lab.drainage_evidence + " vs " + dem.drainage_evidence +
                                 ": eps_v and the stress path cannot agree; compare phi of the effective stresses"});
  if (std::isfinite(lab.eps_a_max) && std::isfinite(dem.eps_a_max) &&
      std::abs(lab.eps_a_max - dem.eps_a_max) > tol.strain_range * std::max(lab.eps_a_max, dem.eps_a_max))
    w.push_back({"strain range", both + ": eps_a to " + pct(lab.eps_a_max) + " vs " + pct(dem.eps_a_max) +
                                     ": compared on eps_a <= " + pct(std::min(lab.eps_a_max, dem.eps_a_max)) +
                                     " (peak and critical state taken in that range)"});
  // The membrane's share of the measured stress scales with E_m t_m / D (ASTM: 4 E t eps_a / D).
  auto share = [](const TestDescription& d) { return d.membrane_e * d.membrane_t / d.diameter; };
  auto props = [](const TestDescription& d) {
    return "E_m " + fmt("%.3g MPa", d.membrane_e / 1e6) + ", t_m " + mm(d.membrane_t) + ", E_m t_m / D " +
           kpa(d.membrane_e * d.membrane_t / d.diameter);
  };
  if (!dem.has_membrane)
    w.push_back({"membrane", both + ": lab membrane vs none (lateral boundary " + dem.lateral_boundary +
                                 "): the DEM stresses carry no membrane term; compare the lab's corrected curves"});
  else if (std::isnan(lab.membrane_e) || std::isnan(lab.membrane_t))
    w.push_back({"membrane", both + ": lab membrane not given (--membrane-E, --membrane-t) vs " +
                                 (std::isnan(dem.membrane_e) ? std::string("unknown") : props(dem)) +
                                 ": the lab curves are not corrected"});
  else if (std::isnan(dem.membrane_e) || std::isnan(dem.membrane_t))
    w.push_back({"membrane", both + ": " + props(lab) + " vs unknown (the run does not record its membrane)"});
  else if (std::isfinite(share(lab)) && std::isfinite(share(dem)) &&
           std::abs(share(lab) - share(dem)) > tol.membrane * std::max(share(lab), share(dem)))
    w.push_back({"membrane", both + ": " + props(lab) + " vs " + props(dem) +
                                 ": the membrane's share of the measured "
                                 "stress differs " +
                                 fmt("%.3g", std::max(share(lab), share(dem)) / std::min(share(lab), share(dem))) +
                                 "x; compare the lab's corrected curves with the DEM's internal ones"});
  return w;
}

// ------------------------------------------------------------------ states

TestCurves cut_curves(const TestCurves& c, double eps_max) {
  TestCurves cut;
  cut.name = c.name;
  cut.sigma_3c = c.sigma_3c;
  for (std::size_t i = 0; i < c.eps_a.size(); ++i) {
    if (!(c.eps_a[i] <= eps_max)) continue;
    cut.eps_a.push_back(c.eps_a[i]);
    cut.q.push_back(c.q[i]);
    cut.p.push_back(c.p[i]);
    cut.phi.push_back(c.phi[i]);
    cut.eps_v.push_back(i < c.eps_v.size() ? c.eps_v[i] : kNaN);
  }
  return cut;
}

CurveStates states_up_to(const TestCurves& c, double eps_max, const StateOptions& opt) {
  const TestCurves cut = cut_curves(c, eps_max);
  if (cut.eps_a.empty()) throw InputError(c.name, "no reading at or below eps_a = " + pct(eps_max));
  CurveStates s;
  s.states = peak_and_critical(cut.eps_a, InvariantSeries{cut.q, cut.p, cut.phi}, opt);
  const double top = *std::max_element(cut.eps_a.begin(), cut.eps_a.end());
  s.cs_from = top - opt.cs_window;
  s.cs_to = top;
  std::vector<double> x, v, phi;
  for (std::size_t i = 0; i < cut.eps_a.size(); ++i)
    if (cut.eps_a[i] >= top - opt.cs_window && std::isfinite(cut.phi[i])) {
      x.push_back(cut.eps_a[i]);
      v.push_back(cut.eps_v[i]);
      phi.push_back(cut.phi[i]);
    }
  s.cs_rows = x.size();
  if (phi.size() > 1) {
    double m = 0, ss = 0;
    for (double f : phi) m += f;
    m /= static_cast<double>(phi.size());
    for (double f : phi) ss += (f - m) * (f - m);
    s.phi_cs_spread = std::sqrt(ss / static_cast<double>(phi.size() - 1));
  }
  try {
    s.eps_v_slope = fit_line(x, v, c.name + ": eps_v slope").slope;
  } catch (const InputError&) {
    // fewer than 3 readings in the window: no slope
  }
  return s;
}

// ------------------------------------------------------------------ calibration

double calibration_objective(const CurveStates& dem, const CurveStates& lab, const ObjectiveOptions& opt) {
  double sum = 0;
  int n = 0;
  auto add = [&](double d) {
    sum += d * d;
    ++n;
  };
  if (opt.peak) add((dem.states.peak.phi - lab.states.peak.phi) * kDeg);
  if (opt.critical) add((dem.states.critical.phi - lab.states.critical.phi) * kDeg);
  if (opt.dilatancy) add((dem.eps_v_slope - lab.eps_v_slope) * opt.dilatancy_weight_deg);
  if (n == 0) throw InputError("--match", "nothing to match: choose peak, cs and/or dilatancy");
  return std::sqrt(sum / n);
}

namespace {
constexpr double kGolden = 0.3819660112501051;  // 2 - golden ratio
}

BracketSearch::BracketSearch(double lo, double hi, int grid, double tol, int max_evaluations)
    : lo_(lo), hi_(hi), tol_(tol), grid_(grid), max_(max_evaluations), a_(lo), b_(hi) {
  if (!(lo < hi)) throw InputError("--vary", "range " + fmt("%g", lo) + ":" + fmt("%g", hi) + ": expected lo < hi");
  if (grid < 3) throw InputError("--grid", std::to_string(grid) + ": at least 3 points bracket a minimum");
  if (!(tol > 0)) throw InputError("--tol", "must be > 0");
}

std::vector<double> BracketSearch::next() const {
  if (stopped_) return {};
  if (xs_.empty()) {
    std::vector<double> g;
    for (int k = 0; k < grid_; ++k) g.push_back(lo_ + (hi_ - lo_) * k / (grid_ - 1));
    return g;
  }
  if (b_ - a_ < tol_ || static_cast<int>(xs_.size()) >= max_) return {};
  // The golden point of the larger side of the best point (towards the interior at an end).
  const double c = best_x_;
  const double d = (b_ - c >= c - a_) ? c + kGolden * (b_ - c) : c - kGolden * (c - a_);
  return {d};
}

void BracketSearch::tell(std::span<const double> f) {
  const std::vector<double> x = next();
  if (f.size() != x.size())
    throw InternalError("BracketSearch::tell: " + std::to_string(f.size()) + " values for " + std::to_string(x.size()) +
                        " points");
  const bool grid = xs_.empty();
  for (std::size_t k = 0; k < x.size(); ++k) {
    xs_.push_back(x[k]);
    fs_.push_back(f[k]);
  }
  if (grid) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < x.size(); ++k)
      if (f[k] < f[best]) best = k;
    best_x_ = x[best];
    best_f_ = f[best];
    a_ = x[best == 0 ? 0 : best - 1];
    b_ = x[best + 1 < x.size() ? best + 1 : best];
    return;
  }
  const double d = x.front(), fd = f.front();
  const double c = best_x_;
  if (fd < best_f_) {
    // d becomes the best point; the old best bounds the bracket on its side
    (d > c ? a_ : b_) = c;
    best_x_ = d;
    best_f_ = fd;
  } else {
    (d > c ? b_ : a_) = d;
  }
}

CalibrationFit fit_calibration(std::span<const CalibrationPoint> points, const CurveStates& lab,
                               const ObjectiveOptions& opt, double lo, double hi) {
  struct Term {
    double target, weight;
    double (*get)(const CurveStates&);
    double* slope_out;
    double* scatter_out;
  };
  CalibrationFit out;
  std::vector<Term> terms;
  if (opt.peak)
    terms.push_back({lab.states.peak.phi, kDeg, [](const CurveStates& s) { return s.states.peak.phi; },
                     &out.dphi_peak_dx, &out.phi_peak_scatter});
  if (opt.critical)
    terms.push_back({lab.states.critical.phi, kDeg, [](const CurveStates& s) { return s.states.critical.phi; },
                     &out.dphi_cs_dx, &out.phi_cs_scatter});
  if (opt.dilatancy)
    terms.push_back({lab.eps_v_slope, opt.dilatancy_weight_deg, [](const CurveStates& s) { return s.eps_v_slope; },
                     nullptr, &out.slope_scatter});
  if (terms.empty()) throw InputError("--match", "nothing to match: choose peak, cs and/or dilatancy");
  double xmin = INFINITY, xmax = -INFINITY;
  std::size_t seeds = 0;
  for (const auto& p : points) {
    xmin = std::min(xmin, p.x);
    xmax = std::max(xmax, p.x);
    seeds = std::max(seeds, p.seeds.size());
  }
  if (!(xmin < xmax)) throw InputError("calibration", "the local model needs at least 2 distinct values of the key");
  // Per term: a line through every (x, seed value), and the pooled within-point scatter.
  double num = 0, den = 0, var = 0;
  std::vector<LineFit> fits;
  for (const Term& t : terms) {
    std::vector<double> x, y;
    double ss = 0;
    std::size_t dof = 0;
    for (const auto& p : points) {
      double m = 0;
      std::size_t n = 0;
      for (const auto& s : p.seeds)
        if (const double v = t.get(s); std::isfinite(v)) {
          x.push_back(p.x);
          y.push_back(v);
          m += v;
          ++n;
        }
      if (n < 2) continue;
      m /= static_cast<double>(n);
      for (const auto& s : p.seeds)
        if (const double v = t.get(s); std::isfinite(v)) ss += (v - m) * (v - m);
      dof += n - 1;
    }
    const double scatter = dof ? std::sqrt(ss / static_cast<double>(dof)) : kNaN;
    *t.scatter_out = scatter;
    const LineFit f = fit_line(x, y, "calibration model");
    if (t.slope_out) *t.slope_out = f.slope;
    fits.push_back(f);
    const double w2 = t.weight * t.weight, b = f.slope;
    num += w2 * b * (t.target - f.intercept);
    den += w2 * b * b;
    var += w2 * w2 * b * b * (std::isfinite(scatter) ? scatter * scatter : 0.0);
  }
  if (!(den > 0)) throw InputError("calibration", "phi does not change with the key over the points: no calibration");
  out.x_unclamped = num / den;
  out.x = std::clamp(out.x_unclamped, lo, hi);
  out.clamped = out.x != out.x_unclamped;
  out.x_scatter = std::sqrt(var) / den;
  if (seeds > 0) out.x_stderr = out.x_scatter / std::sqrt(static_cast<double>(seeds));
  std::size_t k = 0;
  if (opt.peak) {
    out.phi_peak_at_x = fits[k].intercept + fits[k].slope * out.x;
    ++k;
  }
  if (opt.critical) out.phi_cs_at_x = fits[k].intercept + fits[k].slope * out.x;
  return out;
}

}  // namespace tx::corrections
