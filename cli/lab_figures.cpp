#include "cli/lab_figures.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include "cli/figure.hpp"
#include "cli/scene_runs.hpp"
#include "core/error.hpp"
#include "lab/lab_data.hpp"

namespace tx::cli {
namespace {

using Vec = std::vector<double>;
namespace tc = corrections;

enum class Quantity { q, q_over_p, phi, eps_v };

// Lab tests in blues and greens, DEM runs in reds and browns: a curve's family shows its side.
const char* const kLabColours[] = {"#1f77b4", "#2ca02c", "#9467bd", "#17becf", "#7f7f7f"};
const char* const kDemColours[] = {"#d62728", "#ff7f0e", "#8c564b", "#e377c2", "#bcbd22"};
const char* colour(const char* const (&palette)[5], std::size_t k) { return palette[k % 5]; }
// Corrected lab curves: thin shell, ASTM (dots with crosses: its q equals the thin shell's),
// and a third variant (geometric term, hoop tension).
const char* const kCorrectedStyles[] = {"dashed", "linespoints pointtype 2 pointsize 0.8 dashtype 3",
                                        "lines dashtype 5"};

struct Plotted {
  Quantity what;
  bool normalise;
  double value(const tc::TestCurves& c, std::size_t i) const {
    switch (what) {
      case Quantity::q: return normalise ? c.q[i] / c.sigma_3c : c.q[i] * 1e-3;
      case Quantity::q_over_p: return c.q[i] / c.p[i];
      case Quantity::phi: return c.phi[i] * 180 / std::numbers::pi;
      case Quantity::eps_v: return i < c.eps_v.size() ? 100 * c.eps_v[i] : NAN;
    }
    return NAN;
  }
  Vec values(const tc::TestCurves& c) const {
    Vec v(c.eps_a.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = value(c, i);
    return v;
  }
};

Vec percent(const Vec& v) {
  Vec o(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) o[i] = 100 * v[i];
  return o;
}

Series curve(const tc::TestCurves& c, const Plotted& q, const std::string& label, const std::string& colour,
             const std::string& style, double width = 2) {
  Series s{label, percent(c.eps_a), q.values(c), false, style};
  s.color = colour;
  s.width = width;
  return s;
}

Series band(const tc::TestCurves& a, const tc::TestCurves& b, const Plotted& q, const std::string& label,
            const std::string& colour) {
  Series s{label, percent(a.eps_a), q.values(a), false, "band"};
  s.y_high = q.values(b);
  s.color = colour;
  return s;
}

/// b - a at a's abscissae inside b's strain range (NaN outside).
Series difference(const tc::TestCurves& a, const tc::TestCurves& b, const Plotted& q, const std::string& label,
                  const std::string& colour, const std::string& style) {
  const Vec ya = q.values(a), yb = q.values(b);
  Series s{label, percent(a.eps_a), Vec(a.eps_a.size(), NAN), false, style};
  for (std::size_t i = 0; i < ya.size(); ++i) s.y[i] = tc::interpolate(b.eps_a, yb, a.eps_a[i]) - ya[i];
  s.color = colour;
  s.panel = 1;
  return s;
}

/// Peak (largest phi) and critical-state (window mean) markers of one curve.
struct Markers {
  bool peak_titled = false, cs_titled = false;
  std::string peak_label, cs_label;
  void add(Figure& f, const tc::TestCurves& c, const Plotted& q, const std::string& colour, const LabFigureOptions& o) {
    tc::CurveStates st;
    try {
      st = tc::states_up_to(c, o.eps_max, o.states);
    } catch (const InputError&) {
      return;  // no reading in the common range
    }
    Series peak{peak_titled ? "" : peak_label, {}, {}, false, "points pointtype 7 pointsize 2"};
    Series cs{cs_titled ? "" : cs_label, {}, {}, false, "points pointtype 5 pointsize 2"};
    peak_titled = cs_titled = true;
    double sx = 0, sy = 0;
    int n = 0;
    for (std::size_t i = 0; i < c.eps_a.size(); ++i) {
      if (!(c.eps_a[i] <= o.eps_max) || !std::isfinite(c.phi[i])) continue;
      if (c.eps_a[i] == st.states.peak.eps_a && c.phi[i] == st.states.peak.phi && peak.x.empty()) {
        peak.x.push_back(100 * c.eps_a[i]);
        peak.y.push_back(q.value(c, i));
      }
      if (c.eps_a[i] >= st.cs_from && std::isfinite(q.value(c, i))) {
        sx += c.eps_a[i];
        sy += q.value(c, i);
        ++n;
      }
    }
    if (n) {
      cs.x.push_back(100 * sx / n);
      cs.y.push_back(sy / n);
    }
    for (Series* s : {&peak, &cs}) {
      s->color = colour;
      s->width = 1;
      f.series.push_back(*s);
    }
  }
};

std::string names(const std::vector<LabCurveSet>& labs, const std::vector<DemCurveSet>& runs) {
  std::string s;
  for (const auto& l : labs) s += (s.empty() ? "" : ", ") + l.measured.name;
  std::string r;
  for (const auto& d : runs) r += (r.empty() ? "" : ", ") + d.name;
  // a title the figure can show (the legend names every curve)
  if (s.size() > 60) s = std::to_string(labs.size()) + " lab tests";
  if (r.size() > 60) r = std::to_string(runs.size()) + " DEM runs";
  return r.empty() ? s : s + " vs " + r;
}

}  // namespace

LabCurveSet lab_curve_set(const tc::LabTest& t, double membrane_e, double membrane_t, double membrane_nu,
                          tc::CurvatureTerm curvature) {
  LabCurveSet set;
  set.measured = tc::curves_from_lab(t);
  if (!(membrane_e > 0) || !(membrane_t > 0)) return set;
  const tc::StressPath sp = tc::stress_path(t);
  auto corrected = [&](tc::MembraneModel m, tc::CurvatureTerm term) {
    tc::CorrectionOptions co;
    co.membrane = m;
    co.curvature = term;
    co.youngs_modulus = membrane_e;
    co.thickness = membrane_t;
    co.poisson_ratio = membrane_nu;
    co.diameter_c = t.diameter_c;
    const tc::CorrectedPath cp = tc::correct_stress_path(sp, t.cell_pressure, co);
    tc::StressPath out = sp;
    out.sigma_ax = cp.sigma_ax;
    out.sigma_rad = cp.sigma_rad;
    tc::TestCurves c = tc::curves_from_path(t.name, out);
    c.sigma_3c = set.measured.sigma_3c;  // normalised by the test's cell pressure, not the corrected sigma_rad
    return c;
  };
  set.corrected.emplace_back("thin shell", corrected(tc::MembraneModel::thin_shell, tc::CurvatureTerm::none));
  set.corrected.emplace_back("ASTM", corrected(tc::MembraneModel::astm, tc::CurvatureTerm::none));
  if (curvature != tc::CurvatureTerm::none)
    set.corrected.emplace_back(
        curvature == tc::CurvatureTerm::eq7 ? "thin shell + Eq. 7 term" : "thin shell + geometric term",
        corrected(tc::MembraneModel::thin_shell, curvature));
  return set;
}

tc::TestCurves shear_curves(const AnalysedRun& run, const tc::StressPath& sp) {
  tc::StressPath m;
  for (std::size_t i : shear_path_rows(run.table)) {
    m.eps_a.push_back(sp.eps_a[i]);
    m.eps_v.push_back(sp.eps_v[i]);
    m.sigma_ax.push_back(sp.sigma_ax[i]);
    m.sigma_rad.push_back(sp.sigma_rad[i]);
    if (!sp.eps_r.empty()) m.eps_r.push_back(sp.eps_r[i]);
  }
  tc::TestCurves c = tc::curves_from_path(run.name, m);
  if (run.meta.confining_pressure > 0) c.sigma_3c = run.meta.confining_pressure;
  return c;
}

void tell_apart(std::vector<AnalysedRun>& runs, const std::vector<std::string>& paths) {
  std::vector<std::string> named(runs.size());
  for (std::size_t i = 0; i < runs.size(); ++i) {
    std::vector<std::size_t> same;
    for (std::size_t j = 0; j < runs.size(); ++j)
      if (runs[j].name == runs[i].name) same.push_back(j);
    named[i] = runs[i].name;
    if (same.size() < 2) continue;
    const auto mine = stored_scene(runs[i].meta.provenance);
    std::string keys;
    for (const auto& [key, value] : mine) {
      if (key == "numerics.threads") continue;
      bool differs = false;
      for (std::size_t j : same) {
        const auto other = stored_scene(runs[j].meta.provenance);
        const auto it = other.find(key);
        differs = differs || it == other.end() || it->second != value;
      }
      if (!differs) continue;
      // stored to round-trip ("0.34999999999999998"): a number as it would be typed
      std::string shown = value;
      char* end = nullptr;
      const double x = std::strtod(value.c_str(), &end);
      if (!value.empty() && end && *end == '\0') {
        char b[32];
        std::snprintf(b, sizeof b, "%.6g", x);
        shown = b;
      }
      keys += " " + key.substr(key.rfind('.') + 1) + "=" + shown;
    }
    named[i] += keys.empty() ? " (" + std::filesystem::path(paths[i]).filename().string() + ")" : keys;
  }
  for (std::size_t i = 0; i < runs.size(); ++i) runs[i].name = named[i];
}

DemCurveSet dem_curve_set(const AnalysedRun& run, std::vector<std::string>* notes) {
  DemCurveSet d;
  d.name = run.name;
  d.lab_like = shear_curves(run, tc::lab_like_stress_path(run.table, notes, run.name));
  try {
    d.internal = shear_curves(run, tc::stress_path_from_table(run.table, "int", run.name));
  } catch (const InputError&) {
    if (notes) notes->push_back(run.name + ": no internal (Love-Weber) stresses: DEM internal curves left out");
  }
  return d;
}

std::vector<std::filesystem::path> lab_figures(const std::vector<LabCurveSet>& labs,
                                               const std::vector<DemCurveSet>& runs, const LabFigureOptions& opt,
                                               const std::filesystem::path& dir) {
  struct Spec {
    Quantity what;
    const char* stem;
    const char* title;
    std::string ylabel, diff_unit;
  };
  const std::string qlabel =
      opt.normalise_q ? "q / sigma_3c [-] (normalised: the cell pressures differ)" : "deviator stress q [kPa]";
  const Spec specs[] = {
      {Quantity::q, "_q", "Deviator stress", qlabel, opt.normalise_q ? "q / sigma_3c [-]" : "q [kPa]"},
      {Quantity::q_over_p, "_q_over_p", "Stress ratio q/p", "stress ratio q/p [-]", "q/p [-]"},
      {Quantity::phi, "_phi", "Mobilised friction angle", "mobilised friction angle phi [deg]", "phi [deg]"},
      {Quantity::eps_v, "_eps_v", "Volumetric strain", "volumetric strain eps_v [%] (contraction +)", "eps_v [%]"},
  };
  char window[160];
  std::snprintf(window, sizeof window, "critical state: mean over the last %.3g %% of eps_a",
                100 * opt.states.cs_window);
  char peak[160] = "peak: largest phi";
  if (opt.eps_max < 1) std::snprintf(peak, sizeof peak, "peak: largest phi (eps_a <= %.3g %%)", 100 * opt.eps_max);
  std::vector<std::filesystem::path> out;
  for (const Spec& sp : specs) {
    const Plotted q{sp.what, opt.normalise_q};
    const bool strain = sp.what == Quantity::eps_v;  // corrections do not change strains
    Figure f;
    f.name = opt.prefix + sp.stem;
    f.title = std::string(sp.title) + " - " + names(labs, runs);
    f.xlabel = "axial strain eps_a [%]";
    f.ylabel = sp.ylabel;
    f.lower_ylabel = (runs.empty()       ? "corrected - measured: "
                      : labs.size() == 1 ? "DEM - " + labs[0].measured.name + ": "
                                         : "DEM - lab: ") +
                     sp.diff_unit;
    Markers mk{false, false, peak, window};
    for (std::size_t i = 0; i < labs.size(); ++i) {
      const LabCurveSet& l = labs[i];
      const std::string c = colour(kLabColours, i), n = l.measured.name;
      f.series.push_back(curve(l.measured, q, n + ": as measured", c, "lines"));
      if (!strain) {
        for (std::size_t k = 0; k < l.corrected.size(); ++k)
          f.series.push_back(
              curve(l.corrected[k].second, q, n + ": " + l.corrected[k].first, c, kCorrectedStyles[k % 3]));
        if (!l.corrected.empty())
          f.series.push_back(band(l.measured, l.corrected.front().second, q,
                                  n + ": " + l.corrected.front().first + " correction (shaded)", c));
      }
    }
    for (std::size_t j = 0; j < runs.size(); ++j) {
      const DemCurveSet& d = runs[j];
      const std::string c = colour(kDemColours, j);
      if (strain) {
        f.series.push_back(curve(d.lab_like, q, d.name + ": eps_v", c, "lines", 3));
        continue;
      }
      f.series.push_back(curve(d.lab_like, q, d.name + ": as a lab measures it", c, "lines", 3));
      if (!d.internal.eps_a.empty()) {
        f.series.push_back(curve(d.internal, q, d.name + ": internal (Love-Weber)", c, "dashed", 3));
        // one legend line for the bands of every run: they mean the same, in each run's colour
        f.series.push_back(band(d.lab_like, d.internal, q,
                                j > 0 ? "" : (runs.size() > 1 ? "DEM" : d.name) + ": membrane and end effects (shaded)",
                                c));
      }
    }
    for (std::size_t i = 0; i < labs.size(); ++i) {
      mk.add(f, labs[i].measured, q, colour(kLabColours, i), opt);
      if (!strain && !labs[i].corrected.empty())
        mk.add(f, labs[i].corrected.front().second, q, colour(kLabColours, i), opt);
    }
    for (std::size_t j = 0; j < runs.size(); ++j) {
      mk.add(f, runs[j].lab_like, q, colour(kDemColours, j), opt);
      if (!strain && !runs[j].internal.eps_a.empty()) mk.add(f, runs[j].internal, q, colour(kDemColours, j), opt);
    }
    // Second panel: DEM - lab for every pair (like with like), or corrected - measured.
    std::size_t pair = 0;
    for (std::size_t i = 0; i < labs.size(); ++i) {
      const LabCurveSet& l = labs[i];
      if (runs.empty()) {
        if (strain) continue;
        for (std::size_t k = 0; k < l.corrected.size(); ++k)
          f.series.push_back(difference(l.measured, l.corrected[k].second, q,
                                        l.measured.name + ": " + l.corrected[k].first + " - measured",
                                        colour(kLabColours, i), kCorrectedStyles[k % 3]));
        continue;
      }
      for (std::size_t j = 0; j < runs.size(); ++j, ++pair) {
        const DemCurveSet& d = runs[j];
        const std::string c = runs.size() == 1   ? colour(kLabColours, i)
                              : labs.size() == 1 ? colour(kDemColours, j)
                                                 : colour(pair % 2 ? kDemColours : kLabColours, pair / 2);
        // with one lab test the panel's axis names it ("DEM - lab")
        const std::string who = labs.size() == 1 ? d.name : d.name + " - " + l.measured.name;
        if (strain) {
          f.series.push_back(difference(l.measured, d.lab_like, q, who, c, "lines"));
          continue;
        }
        f.series.push_back(difference(l.measured, d.lab_like, q, who + ": as measured", c, "lines"));
        if (!d.internal.eps_a.empty()) {
          const bool corr = !l.corrected.empty();
          f.series.push_back(difference(
              corr ? l.corrected.front().second : l.measured, d.internal, q,
              who + (corr ? ": internal vs " + l.corrected.front().first : ": internal vs measured"), c, "dashed"));
        }
      }
    }
    out.push_back(render(f, dir));
  }
  return out;
}

}  // namespace tx::cli
