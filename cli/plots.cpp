#include "cli/plots.hpp"

#include <cmath>
#include <map>

#include "cli/figure.hpp"
#include "cli/source.hpp"
#include "core/error.hpp"
#include "core/run_io.hpp"
#include "corrections/analysis.hpp"
#include "lab/eq7_fit.hpp"
#include "lab/formulas.hpp"

namespace tx::cli {
namespace {

using Vec = std::vector<double>;

const Vec* col(const AnalysedRun& r, const std::string& name) {
  static thread_local std::map<std::pair<const AnalysedRun*, std::string>, Vec> cache;
  const Column* c = r.table.find(name);
  if (!c) return nullptr;
  const std::vector<bool> rows = shear_rows(r.table);
  Vec v(c->values.size(), NAN);
  bool any = false;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (rows[i] && !std::isnan(c->values[i])) {
      v[i] = c->values[i];
      any = true;
    }
  if (!any) return nullptr;  // absent in every frame shown
  return &(cache[{&r, name}] = std::move(v));
}

Vec scaled(const Vec& v, double f) {
  Vec o(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) o[k] = v[k] * f;
  return o;
}

/// Adds series `y` (scaled) against eps_a in % if the run has both.
bool add_vs_eps_a(Figure& fig, const AnalysedRun& r, const std::string& y, double yscale, const std::string& label,
                  bool right = false, const std::string& style = "lines") {
  const Vec* x = col(r, "eps_a");
  const Vec* v = col(r, y);
  if (!x || !v) return false;
  fig.series.push_back(Series{label, scaled(*x, 100), scaled(*v, yscale), right, style});
  return true;
}

std::string title_of(const std::vector<AnalysedRun>& runs, const std::string& what) {
  std::string names;
  bool hull = false;
  for (const auto& r : runs) {
    names += (names.empty() ? "" : " vs ") + r.name;
    const Column* vs = r.table.find("volume_source");
    hull = hull || (vs && vs->unit.find("grain_convex_hull") != std::string::npos);
  }
  // --volume-from hull: a lower bound of V, every stress too high; said on every figure.
  return what + " - " + names + (hull ? " [V = convex hull of the grain centres: a lower bound]" : "");
}

}  // namespace

std::vector<bool> shear_rows(const Table& table) {
  const Column* st = table.find("stage");
  std::vector<bool> m(table.rows(), true);
  if (!st) return m;
  bool any_shear = false;
  for (double v : st->values) any_shear = any_shear || v == static_cast<double>(Stage::shear);
  if (!any_shear) return m;
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = st->values[i] == static_cast<double>(Stage::shear);
  return m;
}

std::vector<std::size_t> shear_path_rows(const Table& table) {
  std::vector<std::size_t> rows;
  const Column* ea = table.find("eps_a");
  if (!ea) return rows;
  const std::vector<bool> shear = shear_rows(table);
  for (std::size_t i = 0; i < ea->values.size(); ++i) {
    const double e = ea->values[i];
    if (!shear[i] || std::isnan(e) || e < 0 || (!rows.empty() && e <= ea->values[rows.back()])) continue;
    rows.push_back(i);
  }
  return rows;
}

corrections::Eq7Data eq7_data(const AnalysedRun& r) {
  auto need = [&](const std::string& name) -> const Vec& {
    const Column* c = r.table.find(name);
    if (!c)
      throw InputError(r.source.empty() ? r.name : r.source,
                       "analysis column '" + name + "' is missing (is this an analysis of a triaxkit run?)");
    return c->values;
  };
  auto maybe = [&](const std::string& name) -> const Vec* {
    const Column* c = r.table.find(name);
    return c ? &c->values : nullptr;
  };
  corrections::Eq7Data d;
  d.name = r.name;
  d.eps_a = need("eps_a");
  d.eps_r = need("eps_r");
  // Strains are referenced to the first shear frame: fit the shear stage only.
  const std::vector<bool> shear = shear_rows(r.table);
  for (std::size_t i = 0; i < d.eps_a.size(); ++i)
    if (!shear[i]) d.eps_a[i] = NAN;
  const Vec& g5 = need("sigma_g5_ax");
  bool any = false;
  for (double v : g5) any = any || !std::isnan(v);
  if (!any)
    throw InputError(r.source.empty() ? r.name : r.source,
                     "group (5) fluid_membrane is absent: Eq. 7 needs a run with a membrane");
  d.sigma_zz_app_lat = g5;
  // p of the analysis (its column states the source); runs analysed before issue 15: the meta.
  if (const Vec* pc = maybe("confining_pressure")) {
    d.p = *pc;
  } else {
    d.p.assign(d.eps_a.size(), r.meta.confining_pressure > 0 ? r.meta.confining_pressure : NAN);
  }
  bool any_p = false;
  for (double v : d.p) any_p = any_p || v > 0;
  if (!any_p)
    throw InputError(r.source.empty() ? r.name : r.source,
                     "confining pressure unknown: Eq. 7 needs p (analyse the run with --confining-pressure)");
  d.sigma_zz_total = need("sigma_int_zz");  // Eq. 7 fits the total stress: required
  if (const Vec* h = maybe("height")) d.height = *h;
  if (const Vec* a = maybe("a_end")) d.end_area = *a;
  if (const Vec* v = maybe("volume")) d.volume = *v;
  return d;
}

std::string sample_line(const AnalysedRun& r) {
  const Column *v = r.table.find("volume_source"), *h = r.table.find("height_source"),
               *p = r.table.find("confining_pressure");
  if (!v || !h || !p) return "";
  return r.name + ": volume " + v->unit + "; height " + h->unit + "; p" + p->unit.substr(p->unit.find(';') + 1);
}

AnalysedRun load_analysed_run(const std::filesystem::path& path, const RunSourceOptions& options) {
  AnalysedRun r;
  r.name = path.stem().string();
  r.source = path.string();
  const bool fresh = options.sample_given();
  if (options.reader.format.empty() && is_analysis_csv(path)) {
    if (fresh)
      throw InputError(path.string(),
                       "an analysis table cannot take --confining-pressure or sample geometry options: "
                       "give the run itself (or analyse it again with them)");
    r.table = Table::read_csv(path);
    return r;
  }
  if (options.reader.format.empty() && is_run_file(path)) {
    RunReader reader(path);
    r.meta = reader.meta();
    if (!r.meta.name.empty()) r.name = r.meta.name;
    if (!fresh) {
      if (std::optional<Table> t = stored_analysis(path, reader.frame_count())) {  // beside the run, or inside
        r.table = std::move(*t);
        return r;
      }
    }
  }
  // A foreign run (dumps, a YADE export), or a run analysed now with the given options.
  auto src = open_source({path.string()}, options);
  r.meta = src->meta();
  if (!r.meta.name.empty() && !is_run_file(path)) r.name = r.meta.name;
  r.table = corrections::analyze_run(*src, analysis_options(options, path.string()));
  return r;
}

PlotResult make_figures(const std::vector<AnalysedRun>& runs_in, const std::filesystem::path& dir) {
  PlotResult res;
  // Runs of the same scene share a name: tell them apart by their lateral boundary.
  std::vector<AnalysedRun> runs = runs_in;
  for (std::size_t i = 0; i < runs.size(); ++i)
    for (std::size_t j = 0; j < runs.size(); ++j)
      if (i != j && runs_in[i].name == runs_in[j].name) {
        const std::string model =
            runs_in[i].meta.membrane ? runs_in[i].meta.membrane->model : runs_in[i].meta.lateral_boundary;
        runs[i].name = runs_in[i].name + " (" + (model.empty() ? std::to_string(i + 1) : model) + ")";
        break;
      }
  const bool multi = runs.size() > 1;
  auto label = [&](const AnalysedRun& r, const std::string& what) { return multi ? r.name + ": " + what : what; };
  auto emit = [&](Figure& fig, const std::string& why_empty) {
    if (fig.series.empty()) {
      res.skipped.push_back(fig.name + ": " + why_empty);
      return;
    }
    res.figures.push_back(render(fig, dir));
  };
  const std::string eps_a = "axial strain eps_a [%]";

  {  // Fig. 8: stress-strain and volumetric response
    Figure f{"fig08_stress_strain",     title_of(runs, "Deviator stress and volumetric strain"), eps_a,
             "deviator stress q [kPa]", "volumetric strain eps_v [%] (contraction +)",           {}};
    for (const auto& r : runs) {
      add_vs_eps_a(f, r, "q_int", 1e-3, label(r, "q internal (Love-Weber)"));
      add_vs_eps_a(f, r, "q_meas", 1e-3, label(r, "q as measured (platens, A = V/H)"), false, "dashed");
      add_vs_eps_a(f, r, "eps_v", 100, label(r, "eps_v"), true, "linespoints");
    }
    emit(f, "no q or eps_v columns");
  }
  {  // Fig. 9: membrane radial stress vs eps_a
    Figure f{"fig09_membrane_radial_stress",
             title_of(runs, "Membrane radial stress (Eq. 6)"),
             eps_a,
             "membrane radial stress [kPa]",
             "",
             {}};
    for (const auto& r : runs) add_vs_eps_a(f, r, "eq6_left_rad", 1e-3, label(r, "sigma_rad membrane"));
    emit(f, "no membrane in the run(s)");
  }
  {  // Fig. 10: eps_v with the membrane radial stress on two axes
    Figure f{"fig10_volumetric_vs_membrane",
             title_of(runs, "Volumetric strain and membrane radial stress"),
             eps_a,
             "volumetric strain eps_v [%] (contraction +)",
             "membrane radial stress [kPa]",
             {}};
    for (const auto& r : runs) {
      if (!col(r, "eq6_left_rad")) continue;
      add_vs_eps_a(f, r, "eps_v", 100, label(r, "eps_v"));
      add_vs_eps_a(f, r, "eq6_left_rad", 1e-3, label(r, "membrane sigma_rad"), true, "dashed");
    }
    emit(f, "no membrane in the run(s)");
  }
  {  // Fig. 12: membrane models compared (radial and axial membrane stress of every run)
    Figure f{"fig12_membrane_models",
             title_of(runs, "Membrane stress of the models"),
             eps_a,
             "membrane stress [kPa]",
             "",
             {}};
    for (const auto& r : runs) {
      add_vs_eps_a(f, r, "eq6_left_rad", 1e-3, r.name + ": radial");
      add_vs_eps_a(f, r, "eq6_left_ax", 1e-3, r.name + ": axial", false, "dashed");
    }
    emit(f, "no membrane in the run(s)");
  }
  {  // Figs. 13-14: vertical stress components
    Figure f{"fig14_vertical_components",
             title_of(runs, "Vertical stress components"),
             eps_a,
             "vertical stress sigma_zz [kPa]",
             "",
             {}};
    for (const auto& r : runs) {
      add_vs_eps_a(f, r, "sigma_g1_ax", 1e-3, label(r, "platens on grains (1)"));
      const Vec *g1 = col(r, "sigma_g1_ax"), *g4 = col(r, "sigma_g4_ax"), *g5 = col(r, "sigma_g5_ax"),
                *x = col(r, "eps_a");
      if (g1 && g4 && x) {
        Vec s(g1->size());
        for (std::size_t k = 0; k < s.size(); ++k) s[k] = ((*g1)[k] + (*g4)[k]) * 1e-3;
        f.series.push_back(Series{label(r, "platens total (1)+(4)"), scaled(*x, 100), s, false, "dashed"});
      }
      add_vs_eps_a(f, r, "mem_oring_ax", 1e-3, label(r, "membrane + O-rings (4)"), false, "linespoints");
      if (g5) add_vs_eps_a(f, r, "sigma_g5_ax", 1e-3, label(r, "confining pressure on membrane (5)"), false, "points");
      add_vs_eps_a(f, r, "sigma_int_zz", 1e-3, label(r, "internal (Love-Weber)"), false, "lines dashtype 3");
    }
    emit(f, "no vertical stress columns");
  }
  {  // Fig. 15: sigma_zz^app,lat vs radial strain with the Eq. 7 fit and the closed form
    Figure f{"fig15_eq7_fit",
             title_of(runs, "Axial part of the confining pressure (Eq. 7)"),
             "radial expansion -eps_r [%]",
             "sigma_zz^app,lat [kPa]",
             "",
             {}};
    for (const auto& r : runs) {
      const Vec *g5 = col(r, "sigma_g5_ax"), *er = col(r, "eps_r"), *ea = col(r, "eps_a"),
                *cf = col(r, "app_zz_closed");
      if (!g5 || !er || !ea) continue;
      corrections::Eq7Data d;
      try {
        d = eq7_data(r);
      } catch (const InputError& e) {
        res.skipped.push_back("fig15_eq7_fit: " + r.name + ": " + e.message());
        continue;
      }
      const Vec mer = scaled(*er, -100);
      f.series.push_back(Series{label(r, "measured, group (5)"), mer, scaled(*g5, 1e-3), false, "points"});
      try {
        const corrections::Eq7Fit fit = corrections::fit_eq7(d);
        Vec y(er->size());
        for (std::size_t k = 0; k < y.size(); ++k) y[k] = corrections::eq7_sigma_zz(fit.k, d.p[k], (*er)[k]) * 1e-3;
        char buf[96];
        std::snprintf(buf, sizeof buf, "Eq. 7 fit k = %.3f +- %.3f", fit.k, fit.k_stderr);
        f.series.push_back(Series{label(r, buf), mer, y, false, "lines"});
      } catch (const InputError&) {
        // too few frames for a fit: plot the data only
      }
      if (cf)
        f.series.push_back(
            Series{label(r, "closed form p (V_p - H A_end) / V"), mer, scaled(*cf, 1e-3), false, "dashed"});
    }
    emit(f, "no confining-pressure group (5) in the run(s)");
  }
  {  // Figs. 16-17: q and p internal vs as measured with the standard Delta_q
    Figure f{"fig16_q_p_internal_vs_measured",
             title_of(runs, "q and p: internal vs as measured"),
             eps_a,
             "stress [kPa]",
             "",
             {}};
    for (const auto& r : runs) {
      add_vs_eps_a(f, r, "q_int", 1e-3, label(r, "q internal"));
      add_vs_eps_a(f, r, "q_meas", 1e-3, label(r, "q as measured"), false, "dashed");
      add_vs_eps_a(f, r, "p_int", 1e-3, label(r, "p internal"));
      add_vs_eps_a(f, r, "p_meas", 1e-3, label(r, "p as measured"), false, "dashed");
      const Vec *qm = col(r, "q_meas"), *ea = col(r, "eps_a");
      if (qm && ea && r.meta.membrane && r.meta.membrane->thickness > 0 && r.meta.membrane->youngs_modulus > 0 &&
          r.meta.initial_diameter > 0) {  // a peer's membrane may come without E_m or t_m (YADE: no thickness)
        Vec y(qm->size());
        for (std::size_t k = 0; k < y.size(); ++k)
          y[k] = ((*qm)[k] - corrections::astm_delta_q(r.meta.membrane->youngs_modulus, r.meta.membrane->thickness,
                                                       (*ea)[k], r.meta.initial_diameter)) *
                 1e-3;
        f.series.push_back(
            Series{label(r, "q measured - standard Delta_q (ASTM)"), scaled(*ea, 100), y, false, "linespoints"});
      }
    }
    emit(f, "no invariants in the run(s)");
  }
  {  // Fig. 18: phi and the cylindrical components
    Figure f{"fig18_phi_and_components",
             title_of(runs, "Mobilised friction angle and stress components"),
             eps_a,
             "sigma_ax, sigma_rad [kPa]",
             "mobilised friction angle phi [deg]",
             {}};
    for (const auto& r : runs) {
      add_vs_eps_a(f, r, "sigma_ax_int", 1e-3, label(r, "sigma_ax internal"));
      add_vs_eps_a(f, r, "sigma_rad_int", 1e-3, label(r, "sigma_rad internal"));
      add_vs_eps_a(f, r, "sigma_ax_meas", 1e-3, label(r, "sigma_ax measured"), false, "dashed");
      add_vs_eps_a(f, r, "phi_int", 1, label(r, "phi internal"), true, "linespoints");
      add_vs_eps_a(f, r, "phi_meas", 1, label(r, "phi measured"), true, "points");
    }
    emit(f, "no invariants in the run(s)");
  }
  return res;
}

}  // namespace tx::cli
