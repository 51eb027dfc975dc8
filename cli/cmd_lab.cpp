// Membrane corrections on the command line: fit (Eq. 7), table, correct, compare.
//
// Sample runs:
//   triaxkit fit run60.h5 run300.h5 --eps-max 0.1 -o eq7_fit.csv
//   triaxkit table --membrane-E 1.4MPa --membrane-t 0.3mm --diameter 38mm --height 76mm
//                  --cells 60kPa,300kPa --run run.h5 -o corrections.csv
//   triaxkit correct --lab sample_data/lab/CD_100kPa.csv --no-header --axial 1:mm --load 2:kN
//                    --volume 3:cm3 --volume-sign expansion --cell 100kPa --height 200mm --diameter 100mm
//                    --membrane-E 1.4MPa --membrane-t 0.3mm -o corrected.csv
//   triaxkit compare --lab ... run.h5 -o comparison.csv
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "cli/lab_options.hpp"
#include "cli/options.hpp"
#include "cli/plots.hpp"
#include "core/error.hpp"
#include "core/output_path.hpp"
#include "core/units.hpp"
#include "corrections/compare.hpp"
#include "corrections/correction_table.hpp"
#include "corrections/eq7_fit.hpp"
#include "corrections/lab_corrections.hpp"

namespace tx::cli {
namespace {

using Vec = std::vector<double>;

const Vec& need(const AnalysedRun& r, const std::string& name) {
  const Column* c = r.table.find(name);
  if (!c) throw InputError(r.source.empty() ? r.name : r.source, "analysis column '" + name + "' is missing (is this an analysis of a triaxkit run?)");
  return c->values;
}

std::vector<double> parse_list(const std::string& text, Dim dim, const std::string& option) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(parse_quantity(item, dim, "--" + option, true));
  if (v.empty()) throw InputError("--" + option, "expected a comma-separated list");
  return v;
}

struct MembraneArgs {
  std::string e, t, nu = "0.5";
};
/// E_m, t_m and nu_m from the options, each checked under its option's name.
struct MembraneValues {
  double e = 0, t = 0, nu = 0.5;
};
MembraneValues parse_membrane(const MembraneArgs& m) {
  MembraneValues v;
  v.e = parse_quantity(m.e, Dim::pressure, "--membrane-E", true);
  v.t = parse_quantity(m.t, Dim::length, "--membrane-t", true);
  v.nu = parse_quantity(m.nu, Dim::dimensionless, "--membrane-nu");
  if (!(v.e > 0)) throw InputError("--membrane-E", "'" + m.e + "': must be > 0");
  if (!(v.t > 0)) throw InputError("--membrane-t", "'" + m.t + "': must be > 0");
  if (!(v.nu >= 0 && v.nu <= 0.5)) throw InputError("--membrane-nu", "'" + m.nu + "': must be in [0, 0.5]");
  return v;
}

/// The output and its companions are checked before any work; none may replace an input.
void check_outputs(const std::vector<std::filesystem::path>& outs, const std::vector<std::filesystem::path>& inputs) {
  for (const auto& o : outs) {
    check_output_file(o, "-o");
    check_not_an_input(o, inputs, "-o");
  }
}

void add_membrane_options(po::options_description& opts, MembraneArgs& m) {
  opts.add_options()("membrane-E", po::value(&m.e), "membrane Young's modulus E_m, e.g. 1.4MPa")(
      "membrane-t", po::value(&m.t), "membrane thickness t_m, e.g. 0.3mm")(
      "membrane-nu", po::value(&m.nu)->default_value("0.5"), "membrane Poisson ratio (thin shell)");
}

}  // namespace

int cmd_fit(const Args& args) {
  po::options_description opts("fit options");
  std::vector<std::string> inputs;
  std::string out;
  double eps_min = -1, eps_max = 1;
  RunSourceOptions so;
  add_run_source_options(opts, so);
  opts.add_options()("input", po::value(&inputs)->multitoken(),
                     "runs: .h5 files, analysis CSVs or foreign runs (dumps with --pairs/--walls, a YADE folder)")(
      "eps-min", po::value(&eps_min)->default_value(-1), "smallest eps_a of the frames used")(
      "eps-max", po::value(&eps_max)->default_value(1), "largest eps_a of the frames used")(
      "out,o", po::value(&out), "CSV with one row per run (and the pooled fit)");
  po::positional_options_description pos;
  pos.add("input", -1);
  po::variables_map vm;
  if (!parse_options("fit", args, opts, pos, vm, "<run.h5>... [--eps-min e] [--eps-max e] [-o fit.csv]",
                     "  triaxkit fit run60.h5 run300.h5 --eps-max 0.1 -o eq7_fit.csv\n"
                     "  triaxkit fit ../shared/reference/yade/data/membrane_linear_N1000\n"))
    return 0;
  if (inputs.empty()) throw InputError("", "triaxkit fit: no input given (see --help)");
  if (!(eps_min < eps_max))
    throw InputError("--eps-min", std::to_string(eps_min) + " is not below --eps-max " + std::to_string(eps_max) +
                                      ": the strain range is empty");
  if (!out.empty()) check_outputs({out}, {inputs.begin(), inputs.end()});
  corrections::StrainRange range{eps_min, eps_max};
  std::vector<corrections::Eq7Data> data;
  std::vector<std::string> sources;  // printed once every run is read: a failure prints one line
  for (const auto& i : inputs) {
    const AnalysedRun r = load_analysed_run(i, so);
    data.push_back(eq7_data(r));
    if (const std::string l = sample_line(r); !l.empty()) sources.push_back(l);
  }
  for (const std::string& l : sources) std::cerr << l << "\n";
  Table t;
  Column &name_idx = t.add("run_index", "1"), &p = t.add("confining_pressure", "Pa"), &k = t.add("k", "1"),
         &kse = t.add("k_stderr", "1"), &r2 = t.add("r2", "1"), &n = t.add("frames", "1"),
         &rel = t.add("max_rel_error_total", "1"), &rel_app = t.add("max_rel_error_app", "1"),
         &cf = t.add("closed_form_rms_residual", "Pa"), &cfmax = t.add("closed_form_max_rel_error_total", "1"),
         &kcf = t.add("k_closed_form", "1"), &paper = t.add("paper_k1.8_rms_residual", "Pa");
  std::printf("%-24s %8s %8s %8s %8s %5s %10s %12s %8s\n", "run", "p [kPa]", "k", "+-", "R2", "n", "max err", "closed rms",
              "k_cf");
  auto row = [&](const std::string& label, double pressure, const corrections::Eq7Fit& f, double idx) {
    name_idx.values.push_back(idx);
    p.values.push_back(pressure);
    k.values.push_back(f.k);
    kse.values.push_back(f.k_stderr);
    r2.values.push_back(f.r2);
    n.values.push_back(static_cast<double>(f.n));
    rel.values.push_back(f.fit.max_rel_total);
    rel_app.values.push_back(f.fit.max_rel_app);
    cf.values.push_back(f.closed_form.rms);
    cfmax.values.push_back(f.closed_form.max_rel_total);
    kcf.values.push_back(f.k_closed_form);
    paper.values.push_back(f.paper.rms);
    std::printf("%-24s %8.1f %8.4f %8.4f %8.5f %5zu %9.3f%% %10.3g Pa %8.4f\n", label.c_str(), pressure / 1e3, f.k,
                f.k_stderr, f.r2, f.n, 100 * f.fit.max_rel_total, f.closed_form.rms, f.k_closed_form);
  };
  for (std::size_t i = 0; i < data.size(); ++i)
    row(data[i].name, data[i].p.empty() ? NAN : data[i].p.front(), corrections::fit_eq7(data[i], range),
        static_cast<double>(i));
  if (data.size() > 1) row("pooled", NAN, corrections::fit_eq7_pooled(data, range), -1);
  if (!out.empty()) {
    t.write_csv(out);
    std::cout << out << "\n";
  }
  return 0;
}

int cmd_table(const Args& args) {
  po::options_description opts("table options");
  MembraneArgs mem;
  LabArgs lab;
  std::string cells, steps = "0,0.5%,1%,2%,3%,5%,7.5%,10%,15%,20%", run, out = "corrections.csv";
  double k = 1.8;
  add_membrane_options(opts, mem);
  opts.add_options()("cells", po::value(&cells), "cell pressures, comma separated, e.g. 60kPa,300kPa")(
      "steps", po::value(&steps)->default_value(steps), "axial strain steps, comma separated (fractions or %)")(
      "run", po::value(&run), "strain path (eps_a, eps_v) from an analysed DEM run or analysis CSV")(
      "k", po::value(&k)->default_value(1.8), "Eq. 7 constant")(
      "out,o", po::value(&out)->default_value(out), "CSV output; a Markdown table is written beside it (.md)");
  add_lab_options(opts, lab);
  po::variables_map vm;
  if (!parse_options("table", args, opts, {}, vm,
                     "--membrane-E E --membrane-t t --diameter D --height H --cell p[,p...] [--run run.h5 | --lab ...]",
                     "  triaxkit table --membrane-E 1.4MPa --membrane-t 0.3mm --diameter 38mm --height 76mm \\\n"
                     "                 --cells 60kPa,300kPa --run run.h5 -o corrections.csv\n"))
    return 0;
  if (mem.e.empty() || mem.t.empty()) throw InputError("", "triaxkit table: --membrane-E and --membrane-t are required");
  const std::string& diameter = lab.diameter;
  const std::string& height = lab.height;
  if (diameter.empty() || height.empty() || cells.empty())
    throw InputError("", "triaxkit table: --diameter, --height and --cells are required");
  corrections::CorrectionTableSpec spec;
  const MembraneValues mv = parse_membrane(mem);
  spec.youngs_modulus = mv.e;
  spec.thickness = mv.t;
  spec.poisson_ratio = mv.nu;
  spec.diameter = parse_quantity(diameter, Dim::length, "--diameter", true);
  spec.height = parse_quantity(height, Dim::length, "--height", true);
  if (!(spec.diameter > 0)) throw InputError("--diameter", "'" + diameter + "': must be > 0");
  if (!(spec.height > 0)) throw InputError("--height", "'" + height + "': must be > 0");
  spec.cell_pressures = parse_list(cells, Dim::pressure, "cells");
  {
    std::filesystem::path md_out = out;
    md_out.replace_extension(".md");
    std::vector<std::filesystem::path> in;
    if (!run.empty()) in.push_back(run);
    if (!lab.file.empty()) in.push_back(lab.file);
    check_outputs({out, md_out}, in);
  }
  spec.eps_a_steps = parse_list(steps, Dim::dimensionless, "steps");
  if (!(std::isfinite(k) && k >= 0)) throw InputError("--k", std::to_string(k) + ": must be >= 0 (Eq. 7 constant, paper 1.8)");
  spec.k = k;
  Vec eps_a, eps_v;
  if (!run.empty()) {
    const AnalysedRun r = load_analysed_run(run);
    const Vec &a = need(r, "eps_a"), &v = need(r, "eps_v");
    for (std::size_t i : shear_path_rows(r.table))
      if (!std::isnan(v[i])) {
        eps_a.push_back(a[i]);
        eps_v.push_back(v[i]);
      }
  } else if (!lab.file.empty()) {
    const corrections::LabTest t = read_lab(lab);
    for (std::size_t i = 0; i < t.size(); ++i)
      if (eps_a.empty() || t.eps_a[i] > eps_a.back()) {
        eps_a.push_back(t.eps_a[i]);
        eps_v.push_back(t.eps_v[i]);
      }
  } else {
    // No measured path: undrained (constant volume) up to the largest step.
    double top = 0;
    for (double s : spec.eps_a_steps) top = std::max(top, s);
    eps_a = {0, top};
    eps_v = {0, 0};
    std::cerr << "note: no --run or --lab path given: undrained path (eps_v = 0) assumed\n";
  }
  // Keep only the steps inside the path.
  std::vector<double> kept;
  for (double s : spec.eps_a_steps)
    if (!eps_a.empty() && s >= eps_a.front() && s <= eps_a.back()) kept.push_back(s);
    else std::cerr << "note: step eps_a = " << s << " is outside the strain path, left out\n";
  spec.eps_a_steps = kept;
  const Table t = corrections::correction_table(spec, eps_a, eps_v);
  t.write_csv(out);
  std::filesystem::path md = out;
  md.replace_extension(".md");
  corrections::write_markdown(t, md);
  std::cout << out << "\n" << md.string() << "\n";
  return 0;
}

int cmd_correct(const Args& args) {
  po::options_description opts("correct options");
  MembraneArgs mem;
  LabArgs lab;
  std::string model = "thin_shell", curvature = "none", out = "corrected.csv";
  add_membrane_options(opts, mem);
  opts.add_options()("model", po::value(&model)->default_value(model), "membrane model: thin_shell, astm, hoop, none")(
      "curvature", po::value(&curvature)->default_value(curvature),
      "geometric term: none (lab q from A = V/H already has it), eq7, closed_form")(
      "out,o", po::value(&out)->default_value(out), "CSV of the corrected path");
  add_lab_options(opts, lab);
  po::variables_map vm;
  if (!parse_options("correct", args, opts, {}, vm, "--lab FILE [mapping] --membrane-E E --membrane-t t [-o out.csv]",
                     "  triaxkit correct --lab sample_data/lab/CD_100kPa.csv --no-header --axial 1:mm --load 2:kN \\\n"
                     "     --volume 3:cm3 --volume-sign expansion --cell 100kPa --height 200mm --diameter 100mm \\\n"
                     "     --membrane-E 1.4MPa --membrane-t 0.3mm\n"))
    return 0;
  if (!lab.file.empty()) check_outputs({out}, {lab.file});
  const corrections::LabTest t = read_lab(lab);
  corrections::CorrectionOptions co;
  if (model == "thin_shell") co.membrane = corrections::MembraneModel::thin_shell;
  else if (model == "astm") co.membrane = corrections::MembraneModel::astm;
  else if (model == "hoop") co.membrane = corrections::MembraneModel::hoop_tension;
  else if (model == "none") co.membrane = corrections::MembraneModel::none;
  else throw InputError("--model", "'" + model + "': expected thin_shell, astm, hoop or none");
  if (curvature == "none") co.curvature = corrections::CurvatureTerm::none;
  else if (curvature == "eq7") co.curvature = corrections::CurvatureTerm::eq7;
  else if (curvature == "closed_form") co.curvature = corrections::CurvatureTerm::closed_form;
  else throw InputError("--curvature", "'" + curvature + "': expected none, eq7 or closed_form");
  if (co.membrane != corrections::MembraneModel::none) {
    if (mem.e.empty() || mem.t.empty()) throw InputError("", "triaxkit correct: --membrane-E and --membrane-t are required");
    const MembraneValues mv = parse_membrane(mem);
    co.youngs_modulus = mv.e;
    co.thickness = mv.t;
    co.poisson_ratio = mv.nu;
  }
  co.diameter_c = t.diameter_c;
  const corrections::StressPath sp = corrections::stress_path(t);
  const corrections::CorrectedPath cp = corrections::correct_stress_path(sp, t.cell_pressure, co);
  Table o;
  o.add("eps_a", "1").values = sp.eps_a;
  o.add("eps_v", "1").values = sp.eps_v;
  o.add("sigma_ax_meas", "Pa").values = sp.sigma_ax;
  o.add("sigma_rad_meas", "Pa").values = sp.sigma_rad;
  o.add("d_sigma_ax_membrane", "Pa").values = cp.d_sigma_ax_membrane;
  o.add("d_sigma_rad_membrane", "Pa").values = cp.d_sigma_rad_membrane;
  o.add("d_sigma_ax_curvature", "Pa").values = cp.d_sigma_ax_curvature;
  o.add("sigma_ax_true", "Pa").values = cp.sigma_ax;
  o.add("sigma_rad_true", "Pa").values = cp.sigma_rad;
  o.add("q_meas", "Pa").values = cp.measured.q;
  o.add("p_meas", "Pa").values = cp.measured.p;
  o.add("q_true", "Pa").values = cp.corrected.q;
  o.add("p_true", "Pa").values = cp.corrected.p;
  o.add("delta_q", "Pa").values = cp.delta_q;
  o.add("delta_p", "Pa").values = cp.delta_p;
  Vec dphi(cp.delta_phi.size());
  for (std::size_t i = 0; i < dphi.size(); ++i) dphi[i] = cp.delta_phi[i] * 180 / M_PI;
  o.add("delta_phi", "deg").values = dphi;
  // Drop the columns of terms that were not applied (empty vectors).
  auto& cols = o.columns();
  for (auto it = cols.begin(); it != cols.end();)
    it = it->values.empty() ? cols.erase(it) : it + 1;
  o.write_csv(out);
  const corrections::CorrectionSummary s = corrections::summarise(sp.eps_a, cp);
  std::printf("%s: %zu readings, D_c = %.1f mm, H_c = %.1f mm\n", t.name.c_str(), t.size(), t.diameter_c * 1e3,
              t.height_c * 1e3);
  std::printf("peak:           q %.2f -> %.2f kPa (Delta q %.3f kPa), phi %.2f -> %.2f deg\n",
              s.measured.peak.q / 1e3, s.corrected.peak.q / 1e3, s.delta_q_peak / 1e3, s.measured.peak.phi * 180 / M_PI,
              s.corrected.peak.phi * 180 / M_PI);
  std::printf("critical state: q %.2f -> %.2f kPa (Delta q %.3f kPa), phi %.2f -> %.2f deg\n",
              s.measured.critical.q / 1e3, s.corrected.critical.q / 1e3, s.delta_q_cs / 1e3,
              s.measured.critical.phi * 180 / M_PI, s.corrected.critical.phi * 180 / M_PI);
  std::cout << out << "\n";
  return 0;
}

int cmd_compare(const Args& args) {
  po::options_description opts("compare options");
  LabArgs lab;
  std::vector<std::string> runs;
  std::string out = "comparison.csv", dem_stress = "meas";
  RunSourceOptions so;
  opts.add_options()("run", po::value(&runs)->multitoken(),
                     "DEM runs: .h5 files, analysis CSVs or foreign runs (their sample: --confining-pressure, --radius, "
                     "--run-diameter, --run-height, --run-volume, --mesh)")(
      "dem-stress", po::value(&dem_stress)->default_value(dem_stress),
      "DEM stresses to compare: meas (as a lab would measure: platens, A = V/H) or int (Love-Weber)")(
      "out,o", po::value(&out)->default_value(out), "CSV with one row per DEM run");
  add_lab_options(opts, lab);
  add_run_source_options(opts, so, true);
  po::positional_options_description pos;
  pos.add("run", -1);
  po::variables_map vm;
  if (!parse_options("compare", args, opts, pos, vm, "--lab FILE [mapping] <run.h5>... [-o comparison.csv]",
                     "  triaxkit compare --lab sample_data/lab/CD_100kPa.csv --no-header --axial 1:mm --load 2:kN \\\n"
                     "     --volume 3:cm3 --volume-sign expansion --cell 100kPa --height 200mm --diameter 100mm run.h5\n"))
    return 0;
  if (runs.empty()) throw InputError("", "triaxkit compare: give at least one DEM run");
  if (dem_stress != "meas" && dem_stress != "int") throw InputError("--dem-stress", "expected meas or int");
  {
    std::vector<std::filesystem::path> in(runs.begin(), runs.end());
    if (!lab.file.empty()) in.push_back(lab.file);
    check_outputs({out}, in);
  }
  const corrections::LabTest t = read_lab(lab);
  const corrections::TestCurves ref = corrections::curves_from_lab(t);
  std::vector<corrections::TestComparison> rows;
  for (const auto& r : runs) {
    const AnalysedRun a = load_analysed_run(r, so);
    corrections::StressPath sp = corrections::stress_path_from_table(a.table, dem_stress, r);
    // Shear part only, monotonic in eps_a.
    corrections::StressPath m;
    for (std::size_t i : shear_path_rows(a.table)) {
      m.eps_a.push_back(sp.eps_a[i]);
      m.eps_v.push_back(sp.eps_v[i]);
      m.sigma_ax.push_back(sp.sigma_ax[i]);
      m.sigma_rad.push_back(sp.sigma_rad[i]);
      if (!sp.eps_r.empty()) m.eps_r.push_back(sp.eps_r[i]);
    }
    rows.push_back(corrections::compare_tests(ref, corrections::curves_from_path(a.name, m)));
    if (const std::string l = sample_line(a); !l.empty()) std::cerr << l << "\n";  // after its checks: one line on a failure
    const auto& c = rows.back();
    std::printf("%s vs %s: q RMSE %.2f kPa (max %.2f at eps_a %.2f %%), eps_v RMSE %.3f %%, phi RMSE %.2f deg over %zu "
                "points\n",
                c.other.c_str(), c.reference.c_str(), c.q.rmse / 1e3, c.q.max_abs / 1e3, 100 * c.q.x_at_max,
                100 * c.eps_v.rmse, c.phi.rmse * 180 / M_PI, c.q.n);
  }
  corrections::comparison_table(rows).write_csv(out);
  std::cout << out << "\n";
  return 0;
}

}  // namespace tx::cli
