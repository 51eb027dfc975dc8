#pragma once
/// \file The seed paper's Eq. 7 (the axial stress applied by the confining fluid through the
/// deformed lateral membrane), its least-squares fit per run and pooled over runs, and the
/// exact closed form it approximates (docs/physics-notes.md, "an exact identity").
///
/// Eq. 7 in our convention (compression positive, eps_r = 1 - R/R0, bulging < 0):
///   sigma_zz^app,lat = k p (-eps_r),  k ~ 1.8 (paper; written there with expansion positive).
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace tx::corrections {

/// Eq. 7 with a given k [Pa]: k p (-eps_r).
/// \param p cell (confining) pressure [Pa]  \param eps_r radial strain [1] (bulging < 0)
inline double eq7_sigma_zz(double k, double p, double eps_r) { return k * p * (-eps_r); }

/// Exact lateral-pressure axial stress for any membrane shape, p (1 - H A_end / V) [Pa]
/// (physics notes; divergence theorem over the closed surface). \param height H [m] > 0
/// \param end_area A_end, the area enclosed by the attached end rows [m^2] \param volume V [m^3] > 0
double closed_form_sigma_zz(double p, double height, double end_area, double volume);

/// The closed form with A_end = pi R0^2 and R = sqrt(V/(pi H)): p (1 - (1 - eps_r)^-2) [Pa]
/// (~ -2 p eps_r + 3 p eps_r^2: an effective k of 1.86 at 5 % and 1.74 at 10 % expansion).
double closed_form_sigma_zz_eps_r(double p, double eps_r);

/// A least-squares line, y = slope x (+ intercept).
struct LineFit {
  double slope = 0;
  double intercept = 0;         ///< 0 for a fit through the origin
  double slope_stderr = 0;      ///< standard error of the slope (s / sqrt(Sxx); n-1 or n-2 dof)
  double intercept_stderr = 0;  ///< 0 for a fit through the origin
  double r2 = 0;                ///< 1 - SS_res / SS_tot, SS_tot about the mean of y (centred)
  double pearson_r = 0;         ///< Pearson correlation coefficient of x and y
  double rmse = 0;              ///< sqrt(SS_res / n), units of y
  std::size_t n = 0;            ///< points used
};

/// Least squares through the origin (Eigen QR). NaN pairs are skipped.
/// \throws InputError when x and y differ in length or fewer than 2 finite points remain.
LineFit fit_through_origin(std::span<const double> x, std::span<const double> y, const std::string& what = "fit");
/// Least squares with an intercept (Eigen QR). NaN pairs are skipped; >= 3 points needed.
LineFit fit_line(std::span<const double> x, std::span<const double> y, const std::string& what = "fit");

/// One run's frames for the Eq. 7 fit (all columns per frame, SI, compression positive).
struct Eq7Data {
  std::string name;                      ///< run name, for messages
  std::vector<double> eps_a;             ///< axial strain [1], selects the strain range
  std::vector<double> eps_r;             ///< radial strain [1]
  std::vector<double> p;                 ///< cell pressure [Pa]
  std::vector<double> sigma_zz_app_lat;  ///< measured axial stress of the lateral fluid forces, group (5) [Pa]
  std::vector<double> sigma_zz_total;    ///< total axial stress of the sample (e.g. sigma_zz internal) [Pa]
  /// Optional geometry for the exact closed form p (1 - H A_end / V); empty = use the
  /// eps_r form p (1 - (1 - eps_r)^-2).
  std::vector<double> height, end_area, volume;  ///< m, m^2, m^3
};

/// Strain range [eps_a_min, eps_a_max] of the frames used (inclusive).
struct StrainRange {
  double eps_a_min = -std::numeric_limits<double>::infinity();
  double eps_a_max = std::numeric_limits<double>::infinity();
  bool contains(double e) const { return e >= eps_a_min && e <= eps_a_max; }
};

/// Residual statistics of a model of sigma_zz^app,lat on the same frames.
struct ResidualStats {
  double rms = 0;            ///< sqrt(mean r^2) [Pa]
  double max_abs = 0;        ///< max |r| [Pa]
  double max_rel_app = 0;    ///< max |r| / max |sigma_zz^app,lat| over the frames [1]
  double max_rel_total = 0;  ///< max_i |r_i| / |sigma_zz,total_i| [1] (the paper's "< 1 %")
  double eps_a_at_max = 0;   ///< eps_a of the frame with max |r|
};

/// Result of the Eq. 7 fit beside the closed form.
struct Eq7Fit {
  double k = 0;               ///< fitted k [1]
  double k_stderr = 0;        ///< standard error of k [1]
  double r2 = 0;              ///< centred R^2 of the fit
  std::size_t n = 0;          ///< frames used
  ResidualStats fit;          ///< residual of k p (-eps_r)
  ResidualStats paper;        ///< residual of the paper's k = 1.8
  ResidualStats closed_form;  ///< residual of p (1 - H A_end / V) (or its eps_r form)
  /// Least-squares k of the closed form itself on the same frames (what k "should" be if
  /// the sample were a volume-equivalent cylinder with fixed ends).
  double k_closed_form = 0;
};

/// Fits Eq. 7 on the frames of one run within `range`: x = p (-eps_r), y = sigma_zz^app,lat,
/// least squares through the origin.
/// \throws InputError("<name>: column '<c>': ...") for columns of the wrong length, or when
/// fewer than 2 frames fall in the range.
Eq7Fit fit_eq7(const Eq7Data& run, const StrainRange& range = {});
/// Pooled fit: one k over the frames of all runs (each run's frames within `range`).
Eq7Fit fit_eq7_pooled(std::span<const Eq7Data> runs, const StrainRange& range = {});

/// Per-frame columns for plots/tables: x, measured, Eq. 7 with the fitted k, closed form,
/// and the two residuals (all Pa), frames within `range` only.
struct Eq7Frames {
  std::vector<double> eps_a, eps_r, measured, fitted, closed_form, residual_fit, residual_closed_form;
};
Eq7Frames eq7_frames(const Eq7Data& run, double k, const StrainRange& range = {});

}  // namespace tx::corrections
