#pragma once
/// \file Literature formulas for membrane and area corrections of triaxial tests.
///
/// Conventions (docs/physics-notes.md): SI units, compression positive; eps_a = 1 - H/H_c
/// (shortening +), eps_v = 1 - V/V_c (contraction +), eps_r = 1 - R/R_c (bulging < 0); the
/// subscript c means "after consolidation" (the reference state of the shear stage).
/// Sources are tagged as in shared/reference/literature.md: [std] a formula of a standard or
/// paper given from the standard literature, [drv] derived there (assumptions stated).
/// Every function is pure; an argument outside its stated range throws tx::InputError naming it.

namespace tx::corrections {

// ---------------------------------------------------------------- strains and geometry

/// Radial strain of the volume-equivalent right cylinder, eps_r = 1 - R/R_c with
/// R = sqrt(V/(pi H)), i.e. eps_r = 1 - sqrt((1 - eps_v)/(1 - eps_a)) (exact, any strain).
/// \param eps_a axial strain [1], < 1   \param eps_v volumetric strain [1], < 1
double radial_strain(double eps_a, double eps_v);

/// Diameter of a circle of area A: D = sqrt(4 A / pi) [m]; ASTM D4767 uses it for D_c.
/// \param area [m^2], > 0
double diameter_from_area(double area);

/// Undrained (constant-volume) right-cylinder area, A = A_c / (1 - eps_a) [m^2].
/// Source: ASTM D4767 / D2850 [std]. Assumes a right cylinder and no volume change.
double area_undrained(double area_c, double eps_a);

/// Drained right-cylinder area, A = A_c (1 - eps_v) / (1 - eps_a) [m^2], which is exactly the
/// mean area V/H. Source: ASTM D7181 [std]; Baxter & Filz appendix eq. A.1 after La Rochelle
/// et al. (1988) [src]. Assumes a right cylinder (no bulging, no shear plane).
double area_right_cylinder(double area_c, double eps_a, double eps_v);

/// Ratio x = R_mid / R_c of a parabolically bulging sample with both ends held at R_c:
/// profile r(z) = R_c + (R_mid - R_c)(1 - zeta^2), zeta in [-1, 1], volume
/// V = (pi H R_c^2 / 15)(8 x^2 + 4 x + 3), so x = (-1 + sqrt(30 s - 5)) / 4 with
/// s = (1 - eps_v)/(1 - eps_a). Source: literature.md Sec. 1.1 [drv]; concept from Germaine &
/// Ladd (1988, ASTM STP 977) and Zhang & Garga (1997, Can. Geotech. J. 34:749).
/// \throws InputError when s < 1/6 (no real profile).
double parabolic_radius_ratio(double eps_a, double eps_v);

/// Mid-height area of the parabolic bulge above, A_mid = A_c x^2 [m^2] (the area carrying the
/// load where a barrelling sample fails; larger than the mean area V/H when bulging).
double area_parabolic_mid(double area_c, double eps_a, double eps_v);

/// Area shared by the two rigid halves of a sample sliding on one shear plane:
/// A = 2 R^2 acos(s/2R) - (s/2) sqrt(4 R^2 - s^2), s = delta_post / tan(theta) [m^2]
/// (two circles of radius R offset by the horizontal slip s). Source: literature.md Sec. 1.1
/// [drv]; practice from Head's Manual Vol. 3 and La Rochelle et al. (1988) [std].
/// \param radius R [m] > 0  \param delta_post axial shortening after the band formed [m] >= 0
/// \param plane_angle theta, angle of the plane to the horizontal [rad], in (0, pi/2)
/// \throws InputError when the slip s exceeds 2R.
double area_slip_plane(double radius, double delta_post, double plane_angle);

// ---------------------------------------------------------------- membrane corrections

/// Standard membrane correction of the deviator stress,
/// Delta_q = 4 E_m t_m eps_a / D_c [Pa], to be subtracted from the measured q.
/// Source: ASTM D4767-11 / D7181-11 (and D2850) [std], as used in the seed paper (line 256).
/// Assumes the membrane shortens with a right-cylinder specimen as a compression shell
/// (Henkel & Gilbert 1952), uniaxial membrane stress (Poisson coupling ignored), no buckling,
/// no shear plane, no hoop term; corrects q only (not sigma_3 or p).
/// \param youngs_modulus E_m [Pa] > 0  \param thickness t_m [m] > 0
/// \param eps_a axial strain from the end of consolidation [1]  \param diameter_c D_c [m] > 0
double astm_delta_q(double youngs_modulus, double thickness, double eps_a, double diameter_c);

/// Henkel & Gilbert (1952) compression-shell theory: axial force carried by a bonded,
/// barrelling membrane F_m = pi D t_m E_m eps_a [N] (Géotechnique 3(1):20-29) [std].
/// Dividing by pi D^2/4 gives astm_delta_q.
double compression_shell_axial_force(double youngs_modulus, double thickness, double eps_a, double diameter);

/// Henkel & Gilbert (1952) hoop-tension theory for a buckled membrane that carries no axial
/// load: Delta sigma_r = 2 E_m t_m eps_theta / D with eps_theta = D / D_m0 - 1 [Pa], added to
/// the cell pressure (sigma_3,true = sigma_cell + Delta sigma_r). Source [std] via
/// literature.md Sec. 1.2(b). A slack membrane (D < D_m0) carries no hoop force: returns 0.
/// \param diameter current specimen diameter D [m] > 0
/// \param unstretched_diameter D_m0 of the membrane [m] > 0 (D_c when not pre-stretched)
double hoop_tension_delta_sigma_r(double youngs_modulus, double thickness, double diameter,
                                  double unstretched_diameter);

/// Stresses of the thin-shell membrane with axial and radial terms (Fukushima & Tatsuoka
/// 1984; Kuerbis & Vaid 1990; literature.md Sec. 1.2(e) [drv]).
struct ThinShellMembrane {
  double sigma_z = 0;        ///< axial membrane stress [Pa], tension positive (compression < 0)
  double sigma_theta = 0;    ///< hoop membrane stress [Pa], tension positive
  double delta_sigma_a = 0;  ///< 4 t (-sigma_z)/D [Pa]: subtract from the measured axial stress
  double delta_sigma_r = 0;  ///< 2 t sigma_theta/D [Pa]: add to the cell pressure
};

/// Membrane bonded to a right-cylinder specimen: plane stress, linear elastic, small strain,
/// membrane strains eps_z = -eps_a and eps_theta = -eps_r (tension positive),
/// sigma_z = E/(1-nu^2)(eps_z + nu eps_theta), sigma_theta = E/(1-nu^2)(eps_theta + nu eps_z).
/// For nu = 1/2 and eps_v = eps_a + 2 eps_r: Delta sigma_a = (4 E t/3D)(3 eps_a + eps_v),
/// Delta sigma_r = -(4 E t/3D) eps_v, so Delta q equals astm_delta_q for any eps_v while p and
/// sigma_r get a volumetric correction (dilation gives a compressive radial term, as the seed
/// paper found in DEM). Source: literature.md Sec. 1.2(e) [drv].
/// \param poisson_ratio nu_m in [0, 0.5] (latex ~0.5)  \param diameter D [m] (D_c to first order)
ThinShellMembrane thin_shell_membrane(double youngs_modulus, double thickness, double poisson_ratio, double diameter,
                                      double eps_a, double eps_r);

/// Filter-paper side-drain correction of q (ASTM D4767 [std, verify the clause]):
/// Delta q = K_fp P_fp / A_c for eps_a > 2 %, 50 eps_a K_fp P_fp / A_c for eps_a <= 2 % [Pa].
/// \param load_per_perimeter K_fp [N/m] >= 0  \param covered_perimeter P_fp [m] >= 0
double filter_paper_delta_q(double load_per_perimeter, double covered_perimeter, double area_c, double eps_a);

/// Membrane modulus from an extension test on a loop hung over a rod (ASTM D4767 [std];
/// msf1092/Triaxial_Analysis): E_m = (F / A_m) / (dL / L), A_m = 2 t_m w (two layers) [Pa].
/// \param force F [N] > 0  \param strip_width w [m] > 0  \param extension dL [m] > 0  \param length L [m] > 0
double membrane_modulus_from_extension(double force, double thickness, double strip_width, double extension,
                                       double length);

// ---------------------------------------------------------------- invariants

/// Deviator stress q = sigma_ax - sigma_rad [Pa] (physics notes).
inline double deviator(double sigma_ax, double sigma_rad) { return sigma_ax - sigma_rad; }
/// Mean stress p = (sigma_ax + 2 sigma_rad)/3 [Pa].
inline double mean_stress(double sigma_ax, double sigma_rad) { return (sigma_ax + 2 * sigma_rad) / 3; }
/// Mobilised friction angle phi = asin((sigma_1 - sigma_3)/(sigma_1 + sigma_3)) [rad], with
/// sigma_1 / sigma_3 the larger / smaller of the two (effective) stresses; NaN when
/// sigma_1 + sigma_3 <= 0 (no frictional meaning).
double friction_angle(double sigma_ax, double sigma_rad);

}  // namespace tx::corrections
