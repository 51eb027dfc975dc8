#include "lab/eq7_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace tx::corrections {

double closed_form_sigma_zz(double p, double height, double end_area, double volume) {
  if (!(height > 0)) throw InputError("", "height = " + std::to_string(height) + ": must be > 0");
  if (!(volume > 0)) throw InputError("", "volume = " + std::to_string(volume) + ": must be > 0");
  if (!(end_area >= 0)) throw InputError("", "end_area = " + std::to_string(end_area) + ": must be >= 0");
  return p * (1 - height * end_area / volume);
}

double closed_form_sigma_zz_eps_r(double p, double eps_r) {
  if (!(eps_r < 1)) throw InputError("", "eps_r = " + std::to_string(eps_r) + ": must be < 1");
  const double r = 1 - eps_r;
  return p * (1 - 1 / (r * r));
}

namespace {

struct Pairs {
  Eigen::VectorXd x, y;
};

Pairs finite_pairs(std::span<const double> x, std::span<const double> y, const std::string& what,
                   std::size_t min_points) {
  if (x.size() != y.size())
    throw InputError(what,
                     "x and y differ in length (" + std::to_string(x.size()) + " vs " + std::to_string(y.size()) + ")");
  std::vector<double> xs, ys;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      xs.push_back(x[i]);
      ys.push_back(y[i]);
    }
  if (xs.size() < min_points)
    throw InputError(
        what, "needs at least " + std::to_string(min_points) + " finite points, got " + std::to_string(xs.size()));
  Pairs p;
  p.x = Eigen::Map<const Eigen::VectorXd>(xs.data(), static_cast<Eigen::Index>(xs.size()));
  p.y = Eigen::Map<const Eigen::VectorXd>(ys.data(), static_cast<Eigen::Index>(ys.size()));
  return p;
}

double pearson(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  const Eigen::VectorXd dx = x.array() - x.mean();
  const Eigen::VectorXd dy = y.array() - y.mean();
  const double den = std::sqrt(dx.squaredNorm() * dy.squaredNorm());
  return den > 0 ? dx.dot(dy) / den : std::nan("");
}

double centred_r2(const Eigen::VectorXd& y, const Eigen::VectorXd& residual) {
  const double ss_tot = (y.array() - y.mean()).matrix().squaredNorm();
  return ss_tot > 0 ? 1 - residual.squaredNorm() / ss_tot : std::nan("");
}

}  // namespace

LineFit fit_through_origin(std::span<const double> x, std::span<const double> y, const std::string& what) {
  const Pairs d = finite_pairs(x, y, what, 2);
  const Eigen::Index n = d.x.size();
  const Eigen::MatrixXd design = d.x;  // one column
  const Eigen::VectorXd beta = design.colPivHouseholderQr().solve(d.y);
  LineFit f;
  f.n = static_cast<std::size_t>(n);
  f.slope = beta(0);
  const Eigen::VectorXd residual = d.y - design * beta;
  const double sxx = d.x.squaredNorm();
  // One parameter: n - 1 degrees of freedom.
  f.slope_stderr = sxx > 0 ? std::sqrt(residual.squaredNorm() / static_cast<double>(n - 1) / sxx) : std::nan("");
  f.r2 = centred_r2(d.y, residual);
  f.pearson_r = pearson(d.x, d.y);
  f.rmse = std::sqrt(residual.squaredNorm() / static_cast<double>(n));
  return f;
}

LineFit fit_line(std::span<const double> x, std::span<const double> y, const std::string& what) {
  const Pairs d = finite_pairs(x, y, what, 3);
  const Eigen::Index n = d.x.size();
  Eigen::MatrixXd design(n, 2);
  design.col(0) = d.x;
  design.col(1).setOnes();
  const Eigen::VectorXd beta = design.colPivHouseholderQr().solve(d.y);
  LineFit f;
  f.n = static_cast<std::size_t>(n);
  f.slope = beta(0);
  f.intercept = beta(1);
  const Eigen::VectorXd residual = d.y - design * beta;
  const double s2 = residual.squaredNorm() / static_cast<double>(n - 2);
  // Parameter covariance s^2 (X^T X)^-1; 2x2, so the direct inverse is fine.
  const Eigen::Matrix2d cov = s2 * (design.transpose() * design).inverse();
  f.slope_stderr = std::sqrt(cov(0, 0));
  f.intercept_stderr = std::sqrt(cov(1, 1));
  f.r2 = centred_r2(d.y, residual);
  f.pearson_r = pearson(d.x, d.y);
  f.rmse = std::sqrt(residual.squaredNorm() / static_cast<double>(n));
  return f;
}

namespace {

void check_column(const Eq7Data& run, const std::vector<double>& c, const char* name, bool optional) {
  if (optional && c.empty()) return;
  if (c.size() != run.eps_a.size())
    throw InputError(run.name, std::string("column '") + name + "': " + std::to_string(c.size()) +
                                   " values, expected " + std::to_string(run.eps_a.size()) + " (as eps_a)");
}

void check_run(const Eq7Data& run) {
  check_column(run, run.eps_r, "eps_r", false);
  check_column(run, run.p, "p", false);
  check_column(run, run.sigma_zz_app_lat, "sigma_zz_app_lat", false);
  check_column(run, run.sigma_zz_total, "sigma_zz_total", false);
  check_column(run, run.height, "height", true);
  check_column(run, run.end_area, "end_area", true);
  check_column(run, run.volume, "volume", true);
  const bool geometry = !run.height.empty() || !run.end_area.empty() || !run.volume.empty();
  if (geometry && (run.height.empty() || run.end_area.empty() || run.volume.empty()))
    throw InputError(run.name, "columns 'height', 'end_area', 'volume': give all three or none");
}

double closed_form_at(const Eq7Data& run, std::size_t i) {
  if (!run.height.empty()) {
    // A frame without membrane geometry has no closed form (NaN), which is not an input error.
    if (!std::isfinite(run.height[i]) || !std::isfinite(run.end_area[i]) || !std::isfinite(run.volume[i]))
      return std::nan("");
    return closed_form_sigma_zz(run.p[i], run.height[i], run.end_area[i], run.volume[i]);
  }
  return closed_form_sigma_zz_eps_r(run.p[i], run.eps_r[i]);
}

bool usable(const Eq7Data& run, std::size_t i, const StrainRange& range) {
  return range.contains(run.eps_a[i]) && std::isfinite(run.eps_r[i]) && std::isfinite(run.p[i]) &&
         std::isfinite(run.sigma_zz_app_lat[i]);
}

// The frames of all runs that the fit uses, flattened.
struct Flat {
  std::vector<double> eps_a, x, y, total, closed;
};

Flat flatten(std::span<const Eq7Data> runs, const StrainRange& range) {
  Flat f;
  for (const Eq7Data& run : runs) {
    check_run(run);
    for (std::size_t i = 0; i < run.eps_a.size(); ++i) {
      if (!usable(run, i, range)) continue;
      f.eps_a.push_back(run.eps_a[i]);
      f.x.push_back(run.p[i] * (-run.eps_r[i]));
      f.y.push_back(run.sigma_zz_app_lat[i]);
      f.total.push_back(run.sigma_zz_total[i]);
      f.closed.push_back(closed_form_at(run, i));
    }
  }
  return f;
}

ResidualStats residual_stats(const Flat& f, const std::vector<double>& model) {
  ResidualStats s;
  double max_y = 0, sum2 = 0;
  for (double y : f.y) max_y = std::max(max_y, std::abs(y));
  std::size_t n = 0;
  for (std::size_t i = 0; i < f.y.size(); ++i) {
    if (!std::isfinite(model[i])) continue;
    ++n;
    const double r = f.y[i] - model[i];
    sum2 += r * r;
    if (std::abs(r) > s.max_abs) {
      s.max_abs = std::abs(r);
      s.eps_a_at_max = f.eps_a[i];
    }
    if (std::isfinite(f.total[i]) && f.total[i] != 0)
      s.max_rel_total = std::max(s.max_rel_total, std::abs(r) / std::abs(f.total[i]));
  }
  s.rms = n == 0 ? std::nan("") : std::sqrt(sum2 / static_cast<double>(n));
  s.max_rel_app = max_y > 0 ? s.max_abs / max_y : std::nan("");
  return s;
}

Eq7Fit fit_flat(const Flat& f, const std::string& what) {
  const LineFit lf = fit_through_origin(f.x, f.y, what + ": Eq. 7 fit");
  Eq7Fit out;
  out.k = lf.slope;
  out.k_stderr = lf.slope_stderr;
  out.r2 = lf.r2;
  out.n = lf.n;
  std::vector<double> model(f.x.size()), paper(f.x.size());
  for (std::size_t i = 0; i < f.x.size(); ++i) {
    model[i] = out.k * f.x[i];
    paper[i] = 1.8 * f.x[i];
  }
  out.fit = residual_stats(f, model);
  out.paper = residual_stats(f, paper);
  out.closed_form = residual_stats(f, f.closed);
  // k of the closed form: least squares of closed(x) through the origin on the same x.
  out.k_closed_form = fit_through_origin(f.x, f.closed, what + ": closed-form k").slope;
  return out;
}

}  // namespace

Eq7Fit fit_eq7(const Eq7Data& run, const StrainRange& range) {
  return fit_flat(flatten(std::span<const Eq7Data>(&run, 1), range), run.name);
}

Eq7Fit fit_eq7_pooled(std::span<const Eq7Data> runs, const StrainRange& range) {
  std::string names;
  for (const Eq7Data& r : runs) names += (names.empty() ? "" : "+") + r.name;
  return fit_flat(flatten(runs, range), names.empty() ? "pooled" : names);
}

Eq7Frames eq7_frames(const Eq7Data& run, double k, const StrainRange& range) {
  check_run(run);
  Eq7Frames out;
  for (std::size_t i = 0; i < run.eps_a.size(); ++i) {
    if (!usable(run, i, range)) continue;
    const double fitted = eq7_sigma_zz(k, run.p[i], run.eps_r[i]);
    const double closed = closed_form_at(run, i);
    out.eps_a.push_back(run.eps_a[i]);
    out.eps_r.push_back(run.eps_r[i]);
    out.measured.push_back(run.sigma_zz_app_lat[i]);
    out.fitted.push_back(fitted);
    out.closed_form.push_back(closed);
    out.residual_fit.push_back(run.sigma_zz_app_lat[i] - fitted);
    out.residual_closed_form.push_back(run.sigma_zz_app_lat[i] - closed);
  }
  return out;
}

}  // namespace tx::corrections
