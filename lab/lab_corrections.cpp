#include "lab/lab_corrections.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "lab/formulas.hpp"

namespace tx::corrections {

namespace {
void same_length(std::size_t n, std::size_t m, const char* name) {
  if (n != m)
    throw InputError(
        "", std::string("column '") + name + "': " + std::to_string(m) + " values, expected " + std::to_string(n));
}
}  // namespace

InvariantSeries invariants(std::span<const double> sigma_ax, std::span<const double> sigma_rad) {
  same_length(sigma_ax.size(), sigma_rad.size(), "sigma_rad");
  InvariantSeries inv;
  inv.q.resize(sigma_ax.size());
  inv.p.resize(sigma_ax.size());
  inv.phi.resize(sigma_ax.size());
  for (std::size_t i = 0; i < sigma_ax.size(); ++i) {
    inv.q[i] = deviator(sigma_ax[i], sigma_rad[i]);
    inv.p[i] = mean_stress(sigma_ax[i], sigma_rad[i]);
    inv.phi[i] = friction_angle(sigma_ax[i], sigma_rad[i]);
  }
  return inv;
}

CorrectedPath correct_stress_path(const StressPath& m, std::span<const double> cell_pressure,
                                  const CorrectionOptions& opt) {
  const std::size_t n = m.size();
  same_length(n, m.eps_v.size(), "eps_v");
  same_length(n, m.sigma_ax.size(), "sigma_ax");
  same_length(n, m.sigma_rad.size(), "sigma_rad");
  if (!m.eps_r.empty()) same_length(n, m.eps_r.size(), "eps_r");
  if (opt.curvature != CurvatureTerm::none) same_length(n, cell_pressure.size(), "cell_pressure");
  if (opt.membrane != MembraneModel::none) {
    if (!(opt.youngs_modulus > 0)) throw InputError("", "youngs_modulus: membrane E_m must be > 0");
    if (!(opt.thickness > 0)) throw InputError("", "thickness: membrane t_m must be > 0");
    if (!(opt.diameter_c > 0)) throw InputError("", "diameter_c: D_c must be > 0");
  }

  CorrectedPath out;
  out.d_sigma_ax_membrane.assign(n, 0.0);
  out.d_sigma_rad_membrane.assign(n, 0.0);
  out.d_sigma_ax_curvature.assign(n, 0.0);
  out.sigma_ax.resize(n);
  out.sigma_rad.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double eps_a = m.eps_a[i];
    const double eps_r = m.eps_r.empty() ? radial_strain(eps_a, m.eps_v[i]) : m.eps_r[i];
    const double d = opt.current_diameter ? opt.diameter_c * (1 - eps_r) : opt.diameter_c;
    switch (opt.membrane) {
      case MembraneModel::none: break;
      case MembraneModel::astm:
        out.d_sigma_ax_membrane[i] = astm_delta_q(opt.youngs_modulus, opt.thickness, eps_a, d);
        break;
      case MembraneModel::thin_shell: {
        const ThinShellMembrane s =
            thin_shell_membrane(opt.youngs_modulus, opt.thickness, opt.poisson_ratio, d, eps_a, eps_r);
        out.d_sigma_ax_membrane[i] = s.delta_sigma_a;
        out.d_sigma_rad_membrane[i] = s.delta_sigma_r;
        break;
      }
      case MembraneModel::dem_fit: {
        const ThinShellMembrane s =
            thin_shell_membrane(opt.youngs_modulus, opt.thickness, opt.poisson_ratio, d, eps_a, eps_r);
        // Thin-shell theory makes the radial term proportional to E t / D: that carries a fit
        // made on one membrane over to another.
        const double scale = opt.fit_reference_etd > 0
                                 ? opt.youngs_modulus * opt.thickness / opt.diameter_c / opt.fit_reference_etd
                                 : 1.0;
        out.d_sigma_ax_membrane[i] = s.delta_sigma_a;
        out.d_sigma_rad_membrane[i] = scale * (opt.fit_intercept + opt.fit_slope_eps_v * m.eps_v[i]);
        break;
      }
      case MembraneModel::hoop_tension: {
        const double d0 = opt.unstretched_diameter > 0 ? opt.unstretched_diameter : opt.diameter_c;
        // The hoop strain needs the actual diameter, whatever current_diameter says.
        out.d_sigma_rad_membrane[i] =
            hoop_tension_delta_sigma_r(opt.youngs_modulus, opt.thickness, opt.diameter_c * (1 - eps_r), d0);
        break;
      }
    }
    switch (opt.curvature) {
      case CurvatureTerm::none: break;
      case CurvatureTerm::eq7: out.d_sigma_ax_curvature[i] = eq7_sigma_zz(opt.k, cell_pressure[i], eps_r); break;
      case CurvatureTerm::closed_form:
        out.d_sigma_ax_curvature[i] = closed_form_sigma_zz_eps_r(cell_pressure[i], eps_r);
        break;
    }
    out.sigma_ax[i] = m.sigma_ax[i] - out.d_sigma_ax_membrane[i] + out.d_sigma_ax_curvature[i];
    out.sigma_rad[i] = m.sigma_rad[i] + out.d_sigma_rad_membrane[i];
  }
  out.measured = invariants(m.sigma_ax, m.sigma_rad);
  out.corrected = invariants(out.sigma_ax, out.sigma_rad);
  out.delta_q.resize(n);
  out.delta_p.resize(n);
  out.delta_phi.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    out.delta_q[i] = out.corrected.q[i] - out.measured.q[i];
    out.delta_p[i] = out.corrected.p[i] - out.measured.p[i];
    out.delta_phi[i] = out.corrected.phi[i] - out.measured.phi[i];
  }
  return out;
}

PeakAndCritical peak_and_critical(std::span<const double> eps_a, const InvariantSeries& inv, const StateOptions& opt) {
  const std::size_t n = eps_a.size();
  if (n == 0) throw InputError("", "column 'eps_a': empty");
  same_length(n, inv.q.size(), "q");
  same_length(n, inv.p.size(), "p");
  same_length(n, inv.phi.size(), "phi");
  PeakAndCritical out;
  double best = -std::numeric_limits<double>::infinity();
  double eps_max = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isfinite(eps_a[i])) eps_max = std::max(eps_max, eps_a[i]);
    if (std::isfinite(inv.phi[i]) && inv.phi[i] > best) {
      best = inv.phi[i];
      out.peak = {i, eps_a[i], inv.q[i], inv.p[i], inv.phi[i]};
    }
  }
  if (!std::isfinite(best)) throw InputError("", "column 'phi': no finite value (no peak)");
  const double from = eps_max - opt.cs_window;
  double se = 0, sq = 0, sp = 0, sphi = 0;
  std::size_t count = 0;
  bool first = true;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(eps_a[i] >= from) || !std::isfinite(inv.phi[i])) continue;
    if (first) out.critical.index = i;
    first = false;
    se += eps_a[i];
    sq += inv.q[i];
    sp += inv.p[i];
    sphi += inv.phi[i];
    ++count;
  }
  if (count == 0) throw InputError("", "critical state: no finite row within cs_window of the last eps_a");
  const double c = static_cast<double>(count);
  out.critical.eps_a = se / c;
  out.critical.q = sq / c;
  out.critical.p = sp / c;
  out.critical.phi = sphi / c;
  return out;
}

CorrectionSummary summarise(std::span<const double> eps_a, const CorrectedPath& path, const StateOptions& opt) {
  CorrectionSummary s;
  s.measured = peak_and_critical(eps_a, path.measured, opt);
  s.corrected = peak_and_critical(eps_a, path.corrected, opt);
  // At the measured peak's own reading: the corrected peak may fall on another row, and the
  // difference of two maxima would mix the correction with the shape of the curve.
  const std::size_t k = s.measured.peak.index;
  s.delta_q_peak = path.delta_q[k];
  s.delta_p_peak = path.delta_p[k];
  s.delta_phi_peak = path.delta_phi[k];
  s.delta_q_cs = s.corrected.critical.q - s.measured.critical.q;
  s.delta_p_cs = s.corrected.critical.p - s.measured.critical.p;
  s.delta_phi_cs = s.corrected.critical.phi - s.measured.critical.phi;
  return s;
}

MembraneStrainRelation fit_membrane_radial_stress(std::span<const double> eps_a, std::span<const double> eps_v,
                                                  std::span<const double> eps_r,
                                                  std::span<const double> sigma_rad_membrane, const StrainRange& range,
                                                  double youngs_modulus, double thickness, double diameter) {
  const std::size_t n = eps_a.size();
  same_length(n, eps_v.size(), "eps_v");
  same_length(n, eps_r.size(), "eps_r");
  same_length(n, sigma_rad_membrane.size(), "sigma_rad_membrane");
  std::vector<double> ev, er, s;
  for (std::size_t i = 0; i < n; ++i) {
    if (!range.contains(eps_a[i])) continue;
    ev.push_back(eps_v[i]);
    er.push_back(eps_r[i]);
    s.push_back(sigma_rad_membrane[i]);
  }
  MembraneStrainRelation rel;
  rel.vs_eps_v = fit_line(ev, s, "membrane radial stress vs eps_v");
  rel.vs_eps_r = fit_line(er, s, "membrane radial stress vs eps_r");
  rel.thin_shell_slope_eps_v = (youngs_modulus > 0 && thickness > 0 && diameter > 0)
                                   ? -4 * youngs_modulus * thickness / (3 * diameter)
                                   : std::numeric_limits<double>::quiet_NaN();
  return rel;
}

MembraneStrainRelation membrane_relation_from_table(const Table& table, const StrainRange& range, double youngs_modulus,
                                                    double thickness, double diameter, const std::string& what) {
  auto need = [&](const std::string& name) -> const std::vector<double>& {
    const Column* c = table.find(name);
    if (!c) throw InputError(what, "column '" + name + "': not in the table");
    return c->values;
  };
  const std::vector<double>& ea = need("eps_a");
  const std::vector<double>& ev = need("eps_v");
  const std::vector<double>& er = need("eps_r");
  const std::vector<double>& s = need("eq6_left_rad");
  // fit_line skips NaN pairs per fit; drop rows where any column is NaN so both fits use the same rows.
  std::vector<double> a, v, r, m;
  for (std::size_t i = 0; i < std::min({ea.size(), ev.size(), er.size(), s.size()}); ++i) {
    if (!std::isfinite(ea[i]) || !std::isfinite(ev[i]) || !std::isfinite(er[i]) || !std::isfinite(s[i])) continue;
    a.push_back(ea[i]);
    v.push_back(ev[i]);
    r.push_back(er[i]);
    m.push_back(s[i]);
  }
  return fit_membrane_radial_stress(a, v, r, m, range, youngs_modulus, thickness, diameter);
}

StressPath stress_path_from_table(const Table& table, const std::string& suffix, const std::string& what) {
  auto need = [&](const std::string& name) -> const std::vector<double>& {
    const Column* c = table.find(name);
    if (!c) throw InputError(what, "column '" + name + "': not in the table");
    return c->values;
  };
  StressPath sp;
  sp.eps_a = need("eps_a");
  sp.eps_v = need("eps_v");
  if (const Column* c = table.find("eps_r")) sp.eps_r = c->values;
  const Column* ax = table.find("sigma_ax_" + suffix);
  const Column* rad = table.find("sigma_rad_" + suffix);
  if (ax && rad) {
    sp.sigma_ax = ax->values;
    sp.sigma_rad = rad->values;
    return sp;
  }
  const std::vector<double>& q = need("q_" + suffix);
  const std::vector<double>& p = need("p_" + suffix);
  same_length(q.size(), p.size(), ("p_" + suffix).c_str());
  sp.sigma_ax.resize(q.size());
  sp.sigma_rad.resize(q.size());
  // Invert q = a - r, p = (a + 2 r)/3.
  for (std::size_t i = 0; i < q.size(); ++i) {
    sp.sigma_rad[i] = p[i] - q[i] / 3;
    sp.sigma_ax[i] = p[i] + 2 * q[i] / 3;
  }
  return sp;
}

}  // namespace tx::corrections
