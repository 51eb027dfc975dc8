#include "lab/compare.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.hpp"
#include "lab/lab_data.hpp"

namespace tx::corrections {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_monotone(std::span<const double> x, const std::string& what) {
  for (std::size_t i = 1; i < x.size(); ++i)
    if (x[i] < x[i - 1])
      throw InputError(what, "eps_a decreases at row " + std::to_string(i) + " (" + std::to_string(x[i - 1]) + " -> " +
                                 std::to_string(x[i]) + "): sort or trim the series first");
}
}  // namespace

double interpolate(std::span<const double> x, std::span<const double> y, double xq) {
  if (x.size() != y.size() || x.empty()) throw InputError("", "interpolate: x and y must be non-empty, same length");
  check_monotone(x, "interpolate");
  if (!(xq >= x.front() && xq <= x.back())) return kNaN;
  const auto it = std::lower_bound(x.begin(), x.end(), xq);
  const std::size_t j = static_cast<std::size_t>(it - x.begin());
  if (x[j] == xq) return y[j];
  const std::size_t i = j - 1;  // j >= 1 since xq > x.front() here
  const double t = (xq - x[i]) / (x[j] - x[i]);
  return y[i] + t * (y[j] - y[i]);
}

CurveDiff compare_curves(std::span<const double> xa, std::span<const double> ya, std::span<const double> xb,
                         std::span<const double> yb, const std::string& what) {
  if (xa.size() != ya.size() || xb.size() != yb.size()) throw InputError(what, "x and y columns differ in length");
  if (xa.empty() || xb.empty()) throw InputError(what, "empty curve");
  check_monotone(xa, what + ": reference");
  check_monotone(xb, what + ": other");
  CurveDiff d;
  d.x_min = std::max(xa.front(), xb.front());
  d.x_max = std::min(xa.back(), xb.back());
  double sum2 = 0, sum = 0;
  for (std::size_t i = 0; i < xa.size(); ++i) {
    if (xa[i] < d.x_min || xa[i] > d.x_max || !std::isfinite(ya[i])) continue;
    const double b = interpolate(xb, yb, xa[i]);
    if (!std::isfinite(b)) continue;
    const double diff = b - ya[i];
    sum2 += diff * diff;
    sum += diff;
    ++d.n;
    if (std::abs(diff) > d.max_abs) {
      d.max_abs = std::abs(diff);
      d.x_at_max = xa[i];
    }
  }
  if (d.n == 0) throw InputError(what, "the two curves do not overlap in eps_a");
  d.rmse = std::sqrt(sum2 / static_cast<double>(d.n));
  d.mean = sum / static_cast<double>(d.n);
  return d;
}

TestCurves curves_from_path(const std::string& name, const StressPath& path) {
  TestCurves c;
  c.name = name;
  const InvariantSeries inv = invariants(path.sigma_ax, path.sigma_rad);
  c.eps_a = path.eps_a;
  c.eps_v = path.eps_v;
  c.q = inv.q;
  c.p = inv.p;
  c.phi = inv.phi;
  if (!path.sigma_rad.empty()) c.sigma_3c = path.sigma_rad.front();
  return c;
}

TestCurves curves_from_lab(const LabTest& t) { return curves_from_path(t.name, stress_path(t)); }

TestComparison compare_tests(const TestCurves& ref, const TestCurves& other, const StateOptions& opt) {
  TestComparison c;
  c.reference = ref.name;
  c.other = other.name;
  const std::string what = ref.name + " vs " + other.name;
  c.q = compare_curves(ref.eps_a, ref.q, other.eps_a, other.q, what + ": q");
  c.eps_v = compare_curves(ref.eps_a, ref.eps_v, other.eps_a, other.eps_v, what + ": eps_v");
  c.phi = compare_curves(ref.eps_a, ref.phi, other.eps_a, other.phi, what + ": phi");
  auto ratio = [](const std::vector<double>& a, const std::vector<double>& b) {
    std::vector<double> r(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) r[i] = a[i] / b[i];
    return r;
  };
  c.q_over_p = compare_curves(ref.eps_a, ratio(ref.q, ref.p), other.eps_a, ratio(other.q, other.p), what + ": q/p");
  if (std::isfinite(ref.sigma_3c) && std::isfinite(other.sigma_3c) && ref.sigma_3c > 0 && other.sigma_3c > 0) {
    auto scaled = [](std::vector<double> v, double s) {
      for (double& x : v) x /= s;
      return v;
    };
    c.qn = compare_curves(ref.eps_a, scaled(ref.q, ref.sigma_3c), other.eps_a, scaled(other.q, other.sigma_3c),
                          what + ": q/sigma_3c");
  }
  c.reference_states = peak_and_critical(ref.eps_a, InvariantSeries{ref.q, ref.p, ref.phi}, opt);
  c.other_states = peak_and_critical(other.eps_a, InvariantSeries{other.q, other.p, other.phi}, opt);
  return c;
}

Table comparison_table(std::span<const TestComparison> rows) {
  Table t;
  struct Spec {
    const char* name;
    const char* unit;
    double (*get)(const TestComparison&);
  };
  // Names stay in the units of the header so a CSV reader needs no lookup table.
  static const Spec specs[] = {
      {"q_rmse", "Pa", [](const TestComparison& c) { return c.q.rmse; }},
      {"q_max_diff", "Pa", [](const TestComparison& c) { return c.q.max_abs; }},
      {"q_eps_a_at_max", "1", [](const TestComparison& c) { return c.q.x_at_max; }},
      {"eps_v_rmse", "1", [](const TestComparison& c) { return c.eps_v.rmse; }},
      {"eps_v_max_diff", "1", [](const TestComparison& c) { return c.eps_v.max_abs; }},
      {"phi_rmse", "deg", [](const TestComparison& c) { return c.phi.rmse * 180 / std::numbers::pi; }},
      {"phi_max_diff", "deg", [](const TestComparison& c) { return c.phi.max_abs * 180 / std::numbers::pi; }},
      {"eps_a_min", "1", [](const TestComparison& c) { return c.q.x_min; }},
      {"eps_a_max", "1", [](const TestComparison& c) { return c.q.x_max; }},
      {"ref_peak_eps_a", "1", [](const TestComparison& c) { return c.reference_states.peak.eps_a; }},
      {"ref_peak_q", "Pa", [](const TestComparison& c) { return c.reference_states.peak.q; }},
      {"ref_peak_phi", "deg",
       [](const TestComparison& c) { return c.reference_states.peak.phi * 180 / std::numbers::pi; }},
      {"ref_cs_q", "Pa", [](const TestComparison& c) { return c.reference_states.critical.q; }},
      {"ref_cs_phi", "deg",
       [](const TestComparison& c) { return c.reference_states.critical.phi * 180 / std::numbers::pi; }},
      {"other_peak_eps_a", "1", [](const TestComparison& c) { return c.other_states.peak.eps_a; }},
      {"other_peak_q", "Pa", [](const TestComparison& c) { return c.other_states.peak.q; }},
      {"other_peak_phi", "deg",
       [](const TestComparison& c) { return c.other_states.peak.phi * 180 / std::numbers::pi; }},
      {"other_cs_q", "Pa", [](const TestComparison& c) { return c.other_states.critical.q; }},
      {"other_cs_phi", "deg",
       [](const TestComparison& c) { return c.other_states.critical.phi * 180 / std::numbers::pi; }},
      {"q_over_p_rmse", "1", [](const TestComparison& c) { return c.q_over_p.rmse; }},
      {"q_norm_rmse", "1", [](const TestComparison& c) { return c.qn.n ? c.qn.rmse : kNaN; }},
  };
  for (const Spec& s : specs) {
    Column& col = t.add(s.name, s.unit);
    for (const TestComparison& c : rows) col.values.push_back(s.get(c));
  }
  return t;
}

}  // namespace tx::corrections
