// Prints the findings of sample_data/lab/lab_results.md (not a test: numbers to read).
//
// Sample runs:
//   build/tests/lab/tx_lab_findings
// 1. Eq. 7 fitted to its exact closed form over three radial-strain ranges.
// 2. ASTM and thin-shell corrections of the sample lab records (membrane 1.4 MPa, 0.3 mm assumed).
// 3. Lab-vs-lab comparison (CD 100 vs 200 kPa).
// 4. A correction table for the seed paper's sand sample (Markdown).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "lab/compare.hpp"
#include "lab/correction_table.hpp"
#include "lab/eq7_fit.hpp"
#include "lab/lab_corrections.hpp"
#include "lab/lab_data.hpp"

namespace tc = tx::corrections;

namespace {
constexpr double kDeg = 180 / std::numbers::pi;

void report(const std::string& label, const tc::LabTest& t, tc::MembraneModel model) {
  tc::CorrectionOptions o;
  o.membrane = model;
  o.youngs_modulus = 1.4e6;
  o.thickness = 0.3e-3;
  o.diameter_c = t.diameter_c;
  const tc::StressPath sp = tc::stress_path(t);
  const tc::CorrectedPath c = tc::correct_stress_path(sp, t.cell_pressure, o);
  const tc::CorrectionSummary s = tc::summarise(sp.eps_a, c);
  std::printf(
      "%-10s %-10s peak eps_a %.3f q %.1f kPa: dq %.3f dp %.3f kPa dphi %.3f deg | "
      "cs q %.1f kPa: dq %.3f dp %.3f kPa dphi %.3f deg (phi %.2f)\n",
      label.c_str(), model == tc::MembraneModel::astm ? "astm" : "thin_shell", s.measured.peak.eps_a,
      s.measured.peak.q / 1e3, s.delta_q_peak / 1e3, s.delta_p_peak / 1e3, s.delta_phi_peak * kDeg,
      s.measured.critical.q / 1e3, s.delta_q_cs / 1e3, s.delta_p_cs / 1e3, s.delta_phi_cs * kDeg,
      s.measured.critical.phi * kDeg);
}
}  // namespace

int main() {
  // 1. Closed form p (1 - (1 - eps_r)^-2) sampled on 101 frames, p = 1.
  for (double top : {0.05, 0.10, 0.20}) {
    tc::Eq7Data d;
    d.name = "closed_form";
    for (int i = 0; i <= 100; ++i) {
      const double e = -top * i / 100;
      d.eps_a.push_back(i);
      d.eps_r.push_back(e);
      d.p.push_back(1);
      d.sigma_zz_app_lat.push_back(tc::closed_form_sigma_zz_eps_r(1, e));
      d.sigma_zz_total.push_back(NAN);
    }
    const tc::Eq7Fit f = tc::fit_eq7(d);
    std::printf(
        "closed form, eps_r in [-%.2f, 0]: LSQ k = %.4f (pointwise k at the end %.4f); "
        "k = 1.8 max abs residual %.4f p\n",
        top, f.k, tc::closed_form_sigma_zz_eps_r(1, -top) / top, f.paper.max_abs);
  }
  // 2. Lab records.
  const std::string root = std::string(TX_SOURCE_DIR) + "/sample_data/lab/";
  const tc::LabTest g = tc::read_gdslab(root + "TRIAX10m_Rawdata.csv");
  std::printf("TRIAX10m: %zu readings, H_c %.4f mm, D_c %.4f mm, eps_a at the end %.4f\n", g.size(), g.height_c * 1e3,
              g.diameter_c * 1e3, g.eps_a.back());
  report("TRIAX10m", g, tc::MembraneModel::astm);
  report("TRIAX10m", g, tc::MembraneModel::thin_shell);
  std::vector<tc::TestCurves> cds;
  for (int p : {100, 200, 400}) {
    tc::LabCsvMapping m;
    m.has_header = false;
    m.axial = {"", 1, "mm"};
    m.load = {"", 2, "kN"};
    m.volume = tc::ColumnRef{"", 3, "cm3"};
    m.volume_sign = tc::VolumeSign::expansion_positive;  // the app's volume lost is Vb0 - Vb
    m.cell_pressure_value = p * 1e3;
    m.height = 0.2;
    m.diameter = 0.1;
    const std::string label = "CD_" + std::to_string(p) + "kPa";
    const tc::LabTest t = tc::read_lab_csv(root + label + ".csv", m);
    report(label, t, tc::MembraneModel::astm);
    report(label, t, tc::MembraneModel::thin_shell);
    std::printf("  eps_v at the end %.4f, smallest %.4f\n", t.eps_v.back(),
                *std::min_element(t.eps_v.begin(), t.eps_v.end()));
    cds.push_back(tc::curves_from_lab(t));
  }
  // 3. Comparison machinery on two real curves.
  const tc::TestComparison c = tc::compare_tests(cds[0], cds[1]);
  std::printf(
      "CD_100kPa vs CD_200kPa: q RMSE %.2f kPa (max %.2f at eps_a %.3f), eps_v RMSE %.5f, "
      "phi RMSE %.3f deg, %zu points\n",
      c.q.rmse / 1e3, c.q.max_abs / 1e3, c.q.x_at_max, c.eps_v.rmse, c.phi.rmse * kDeg, c.q.n);
  // 4. Sand sample of the seed paper on a dilating path eps_v = -0.2 eps_a.
  tc::CorrectionTableSpec s;
  s.youngs_modulus = 1.4e6;
  s.thickness = 0.3e-3;
  s.diameter = 0.038;
  s.height = 0.076;
  s.cell_pressures = {60e3, 300e3};
  s.eps_a_steps = {0.05, 0.1, 0.2, 0.3};
  const std::vector<double> ea{0, 0.3}, ev{0, -0.06};
  tc::MarkdownOptions mo;
  mo.significant = 3;
  std::printf("%s", tc::to_markdown(tc::correction_table(s, ea, ev), mo).c_str());
  return 0;
}
