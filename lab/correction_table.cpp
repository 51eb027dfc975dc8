#include "lab/correction_table.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>

#include "core/error.hpp"
#include "lab/compare.hpp"
#include "lab/eq7_fit.hpp"
#include "lab/formulas.hpp"

namespace tx::corrections {

Table correction_table(const CorrectionTableSpec& s, std::span<const double> eps_a, std::span<const double> eps_v) {
  const std::string loc = "correction table";
  if (!(s.youngs_modulus > 0)) throw InputError(loc, "youngs_modulus: E_m must be > 0");
  if (!(s.thickness > 0)) throw InputError(loc, "thickness: t_m must be > 0");
  if (!(s.diameter > 0)) throw InputError(loc, "diameter: D_c must be > 0");
  if (!(s.height > 0)) throw InputError(loc, "height: H_c must be > 0");
  if (s.cell_pressures.empty()) throw InputError(loc, "cell_pressures: give at least one");
  if (eps_a.size() != eps_v.size() || eps_a.empty())
    throw InputError(loc, "strain path: eps_a and eps_v must be non-empty and of the same length");

  std::vector<double> ea, ev;
  if (s.eps_a_steps.empty()) {
    ea.assign(eps_a.begin(), eps_a.end());
    ev.assign(eps_v.begin(), eps_v.end());
  } else {
    for (double e : s.eps_a_steps) {
      const double v = interpolate(eps_a, eps_v, e);
      if (!std::isfinite(v))
        throw InputError(loc, "eps_a_steps: " + std::to_string(e) + " is outside the strain path [" +
                                  std::to_string(eps_a.front()) + ", " + std::to_string(eps_a.back()) + "]");
      ea.push_back(e);
      ev.push_back(v);
    }
  }

  const double area_c = std::numbers::pi * s.diameter * s.diameter / 4;
  const bool filter = s.filter_load_per_perimeter > 0;
  Table t;
  // Column order as documented in the header; filled row by row below.
  const std::vector<std::pair<const char*, const char*>> names = {{"cell_pressure", "Pa"},
                                                                  {"eps_a", "1"},
                                                                  {"eps_v", "1"},
                                                                  {"eps_r", "1"},
                                                                  {"height", "m"},
                                                                  {"area_right_cylinder", "m2"},
                                                                  {"area_parabolic_mid", "m2"},
                                                                  {"diameter", "m"},
                                                                  {"d_q_astm", "Pa"},
                                                                  {"d_sigma_ax_thin_shell", "Pa"},
                                                                  {"d_sigma_rad_thin_shell", "Pa"},
                                                                  {"d_q_thin_shell", "Pa"},
                                                                  {"d_p_thin_shell", "Pa"},
                                                                  {"d_sigma_rad_hoop", "Pa"},
                                                                  {"d_q_hoop", "Pa"},
                                                                  {"d_p_hoop", "Pa"},
                                                                  {"sigma_zz_eq7", "Pa"},
                                                                  {"sigma_zz_closed_form", "Pa"},
                                                                  {"d_q_filter_paper", "Pa"},
                                                                  {"d_q_astm_rel_cell", "1"}};
  for (const auto& [name, unit] : names) {
    if (!filter && std::string(name) == "d_q_filter_paper") continue;
    t.add(name, unit);
  }
  auto put = [&](const char* name, double v) { t.find(name)->values.push_back(v); };
  for (double p : s.cell_pressures) {
    for (std::size_t i = 0; i < ea.size(); ++i) {
      const double eps_r = radial_strain(ea[i], ev[i]);
      const double d = s.diameter * (1 - eps_r);
      const double dq_astm = astm_delta_q(s.youngs_modulus, s.thickness, ea[i], s.diameter);
      const ThinShellMembrane m =
          thin_shell_membrane(s.youngs_modulus, s.thickness, s.poisson_ratio, s.diameter, ea[i], eps_r);
      const double hoop = hoop_tension_delta_sigma_r(s.youngs_modulus, s.thickness, d, s.diameter);
      put("cell_pressure", p);
      put("eps_a", ea[i]);
      put("eps_v", ev[i]);
      put("eps_r", eps_r);
      put("height", s.height * (1 - ea[i]));
      put("area_right_cylinder", area_right_cylinder(area_c, ea[i], ev[i]));
      put("area_parabolic_mid", area_parabolic_mid(area_c, ea[i], ev[i]));
      put("diameter", d);
      put("d_q_astm", dq_astm);
      put("d_sigma_ax_thin_shell", m.delta_sigma_a);
      put("d_sigma_rad_thin_shell", m.delta_sigma_r);
      // true - measured: q loses d_sigma_ax and d_sigma_rad; p loses d_sigma_ax/3, gains 2 d_sigma_rad/3.
      put("d_q_thin_shell", -m.delta_sigma_a - m.delta_sigma_r);
      put("d_p_thin_shell", (-m.delta_sigma_a + 2 * m.delta_sigma_r) / 3);
      put("d_sigma_rad_hoop", hoop);
      put("d_q_hoop", -hoop);
      put("d_p_hoop", 2 * hoop / 3);
      put("sigma_zz_eq7", eq7_sigma_zz(s.k, p, eps_r));
      put("sigma_zz_closed_form", closed_form_sigma_zz_eps_r(p, eps_r));
      if (filter)
        put("d_q_filter_paper",
            filter_paper_delta_q(s.filter_load_per_perimeter, s.filter_covered_perimeter, area_c, ea[i]));
      put("d_q_astm_rel_cell", p > 0 ? dq_astm / p : std::nan(""));
    }
  }
  return t;
}

Table dem_vs_standard_table(const Table& a, const CorrectionTableSpec& s, const std::string& what) {
  if (!(s.youngs_modulus > 0)) throw InputError(what, "youngs_modulus: E_m must be > 0");
  if (!(s.thickness > 0)) throw InputError(what, "thickness: t_m must be > 0");
  if (!(s.diameter > 0)) throw InputError(what, "diameter: D_c must be > 0");
  if (s.cell_pressures.empty()) throw InputError(what, "cell_pressures: give the run's confining pressure");
  auto need = [&](const char* name) -> const std::vector<double>& {
    const Column* c = a.find(name);
    if (!c) throw InputError(what, std::string("column '") + name + "': not in the table");
    return c->values;
  };
  auto maybe = [&](const char* name) -> const std::vector<double>* {
    const Column* c = a.find(name);
    return c ? &c->values : nullptr;
  };
  const std::vector<double>& ea = need("eps_a");
  const std::vector<double>& ev = need("eps_v");
  const std::vector<double>& er = need("eps_r");
  const std::vector<double>& qi = need("q_int");
  const std::vector<double>& qm = need("q_meas");
  const std::vector<double>& pi = need("p_int");
  const std::vector<double>& pm = need("p_meas");
  const std::vector<double>* mem = maybe("eq6_left_rad");
  const std::vector<double>* g5 = maybe("sigma_g5_ax");
  const std::vector<double>* cf = maybe("app_zz_closed");
  const double p = s.cell_pressures.front();
  const double nan = std::nan("");
  Table t;
  const char* names[] = {"eps_a",
                         "eps_v",
                         "eps_r",
                         "delta_q_dem",
                         "delta_p_dem",
                         "d_q_astm",
                         "d_q_thin_shell",
                         "d_p_thin_shell",
                         "d_sigma_rad_thin_shell",
                         "membrane_rad",
                         "sigma_zz_app_lat",
                         "sigma_zz_eq7",
                         "sigma_zz_closed_form"};
  for (const char* n : names) {
    if ((!mem && std::string(n) == "membrane_rad") || (!g5 && std::string(n) == "sigma_zz_app_lat")) continue;
    t.add(n, std::string(n).rfind("eps_", 0) == 0 ? "1" : "Pa");
  }
  auto put = [&](const char* name, double v) {
    if (Column* c = t.find(name)) c->values.push_back(v);
  };
  for (std::size_t i = 0; i < ea.size(); ++i) {
    const bool ok = std::isfinite(ea[i]) && std::isfinite(er[i]) && ea[i] < 1 && er[i] < 1;
    put("eps_a", ea[i]);
    put("eps_v", i < ev.size() ? ev[i] : nan);
    put("eps_r", er[i]);
    put("delta_q_dem", i < qi.size() && i < qm.size() ? qi[i] - qm[i] : nan);
    put("delta_p_dem", i < pi.size() && i < pm.size() ? pi[i] - pm[i] : nan);
    if (ok) {
      const ThinShellMembrane m =
          thin_shell_membrane(s.youngs_modulus, s.thickness, s.poisson_ratio, s.diameter, ea[i], er[i]);
      put("d_q_astm", astm_delta_q(s.youngs_modulus, s.thickness, ea[i], s.diameter));
      put("d_q_thin_shell", -m.delta_sigma_a - m.delta_sigma_r);
      put("d_p_thin_shell", (-m.delta_sigma_a + 2 * m.delta_sigma_r) / 3);
      put("d_sigma_rad_thin_shell", m.delta_sigma_r);
      put("sigma_zz_eq7", eq7_sigma_zz(s.k, p, er[i]));
      put("sigma_zz_closed_form", cf && i < cf->size() ? (*cf)[i] : closed_form_sigma_zz_eps_r(p, er[i]));
    } else {
      for (const char* n : {"d_q_astm", "d_q_thin_shell", "d_p_thin_shell", "d_sigma_rad_thin_shell", "sigma_zz_eq7",
                            "sigma_zz_closed_form"})
        put(n, nan);
    }
    if (mem) put("membrane_rad", i < mem->size() ? (*mem)[i] : nan);
    if (g5) put("sigma_zz_app_lat", i < g5->size() ? (*g5)[i] : nan);
  }
  return t;
}

namespace {
std::string format_number(double v, int significant) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", significant, v);
  return buf;
}
}  // namespace

std::string to_markdown(const Table& table, const MarkdownOptions& opt) {
  std::vector<double> scale(table.columns().size(), 1.0);
  std::string head = "|", rule = "|";
  for (std::size_t k = 0; k < table.columns().size(); ++k) {
    const Column& c = table.columns()[k];
    std::string unit = c.unit;
    if (opt.pa_as_kpa) {
      if (unit == "Pa") {
        unit = "kPa";
        scale[k] = 1e-3;
      } else if (unit == "m") {
        unit = "mm";
        scale[k] = 1e3;
      } else if (unit == "m2") {
        unit = "mm2";
        scale[k] = 1e6;
      }
    }
    head += " " + c.name + " [" + unit + "] |";
    rule += " ---: |";
  }
  std::string out = head + "\n" + rule + "\n";
  for (std::size_t i = 0; i < table.rows(); ++i) {
    out += "|";
    for (std::size_t k = 0; k < table.columns().size(); ++k)
      out += " " + format_number(table.columns()[k].values[i] * scale[k], opt.significant) + " |";
    out += "\n";
  }
  return out;
}

void write_markdown(const Table& table, const std::filesystem::path& path, const MarkdownOptions& opt) {
  const std::string text = to_markdown(table, opt);
  std::filesystem::path tmp = path;
  tmp += ".partial";
  {
    std::ofstream out(tmp);
    if (!out) throw InputError(path.string(), "cannot open for writing");
    out << text;
    if (!out) throw InputError(path.string(), "write failed");
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace tx::corrections
