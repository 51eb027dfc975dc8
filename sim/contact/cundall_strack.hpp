#pragma once
/// \file Cundall-Strack tangential friction with history, the sub-model the contact laws share
/// (reference/dem-physics.md section 1.3; LIGGGHTS `tangential history`): an elastic spring xi
/// on the contact plane, rotated with it, incremented with the tangential velocity, and a
/// Coulomb cap mu F_n. The history of a contact is xi (3, m) and the spring stiffness k_t of its
/// last step (N/m), four doubles.
#include <cmath>

#include "sim/contact/geometry.hpp"

namespace tx::sim::contact {

/// Doubles of history per contact.
inline constexpr int kCundallStrackHistory = 4;

/// How the sliding spring is reset to the capped force, xi = -F_t / k_t: grain pairs multiply
/// by 1/k_t, the platens divide (the two operation orders the sites had before the contact-law
/// seam; kept so that results stay bit for bit).
enum class SlipReset { reciprocal, divide };

/// Tangential force t (N) on this body of a contact with tangential spring stiffness `kt`
/// (N/m), tangential damping `gt` (N s/m) and Coulomb cap `cap` = mu F_n (N); updates the
/// history h (xi, k_t) and books the dissipated energy (J) in `dissipated`. `vn` = v . n.
template <SlipReset kReset = SlipReset::reciprocal>
inline void cundall_strack(const ContactGeometry& g, double vn, double kt, double gt, double cap, double* h, double dt,
                           double& dissipated, double t[3]) noexcept {
  const double n0 = g.n[0], n1 = g.n[1], n2 = g.n[2];
  const double vt0 = g.v[0] - vn * n0, vt1 = g.v[1] - vn * n1, vt2 = g.v[2] - vn * n2;
  // Written with selects instead of branches (the same values as the branches they replace:
  // each select picks an IEEE result computed either way) so that the grain-pair loop
  // vectorises over contacts; the quotients and roots a branch would skip are computed and
  // dropped (never used when their operand is 0).
  // rotate the spring onto the current contact plane, keeping its length
  const double hx0 = h[0], hx1 = h[1], hx2 = h[2];
  const double hn = hx0 * n0 + hx1 * n1 + hx2 * n2;
  const double old2 = hx0 * hx0 + hx1 * hx1 + hx2 * hx2;
  const double p0 = hx0 - hn * n0, p1 = hx1 - hn * n1, p2 = hx2 - hn * n2;
  const double new2 = p0 * p0 + p1 * p1 + p2 * p2;
  // rescale to the old length; below 1e-10 the length lost by the projection
  // (hn^2/2|xi|^2 per step) is negligible over any run, and the sqrt is saved
  // (hn = 0 never rescales: 0 > 1e-10 old2 is false)
  const bool rotated = hn != 0, rescaled = (hn * hn > 1e-10 * old2) & (new2 > 0);
  const double rs = std::sqrt(old2 / new2);
  double h0 = rescaled ? p0 * rs : (rotated ? p0 : hx0);
  double h1 = rescaled ? p1 * rs : (rotated ? p1 : hx1);
  double h2 = rescaled ? p2 * rs : (rotated ? p2 : hx2);
  const double kp = h[3];
  const double ho0 = h0, ho1 = h1, ho2 = h2;  // xi_n on the current plane
  h0 += vt0 * dt;
  h1 += vt1 * dt;
  h2 += vt2 * dt;
  double ft0 = -kt * h0 - gt * vt0, ft1 = -kt * h1 - gt * vt1, ft2 = -kt * h2 - gt * vt2;
  const double ft2n = ft0 * ft0 + ft1 * ft1 + ft2 * ft2;
  // sliding: the spring alone carries the capped force and the dashpot drops out, as in
  // LIGGGHTS. (LAMMPS keeps the dashpot's part, xi = -(F_t + gamma_t v_t) / k_t: on a
  // grazing Hertz contact, k_t ~ a and gamma_t ~ sqrt(a), that spring stretches as
  // 1/sqrt(a), tens of microns on a nm overlap, and its energy jumps a thousandfold when
  // the overlap grows.)
  const bool sliding = ft2n > cap * cap;
  const double cs = cap / std::sqrt(ft2n);
  ft0 = sliding ? ft0 * cs : ft0;
  ft1 = sliding ? ft1 * cs : ft1;
  ft2 = sliding ? ft2 * cs : ft2;
  double r0, r1, r2;  // the spring that carries the capped force
  if constexpr (kReset == SlipReset::divide) {
    r0 = -ft0 / kt;
    r1 = -ft1 / kt;
    r2 = -ft2 / kt;
  } else {
    const double ikt = 1.0 / kt;
    r0 = -ft0 * ikt;
    r1 = -ft1 * ikt;
    r2 = -ft2 * ikt;
  }
  h0 = sliding ? r0 : h0;
  h1 = sliding ? r1 : h1;
  h2 = sliding ? r2 : h2;
  const double gv = sliding ? 0.0 : gt;  // the dashpot's share of the force: none while sliding
  // dissipated: viscous gamma_t |v_t|^2 dt while sticking, plus the spring's: the work of its
  // force over this increment (trapezoid of k xi before and after, the work velocity-Verlet
  // does) less the change of its stored energy 1/2 k_t |xi|^2. Zero while sticking at fixed
  // k_t; mu F_n |v_t| dt while sliding; it also books 1/2 |xi|^2 dk_t, the energy the spring
  // gains or loses as k_t follows the overlap (Mindlin's law is not conservative: no force
  // does that work).
  const double kx0 = kp * ho0 + kt * h0, kx1 = kp * ho1 + kt * h1, kx2 = kp * ho2 + kt * h2;
  dissipated += gv * (vt0 * vt0 + vt1 * vt1 + vt2 * vt2) * dt + 0.5 * dt * (kx0 * vt0 + kx1 * vt1 + kx2 * vt2) -
                0.5 * (kt * (h0 * h0 + h1 * h1 + h2 * h2) - kp * (ho0 * ho0 + ho1 * ho1 + ho2 * ho2));
  h[0] = h0;
  h[1] = h1;
  h[2] = h2;
  h[3] = kt;
  t[0] = ft0;
  t[1] = ft1;
  t[2] = ft2;
}

/// Cundall-Strack for a law with Coulomb coefficient mu: with mu = 0 no spring (h unchanged,
/// t = 0, nothing dissipated). Selects rather than a branch on mu (the same values) so that
/// the grain-pair loop vectorises; the spring is computed and dropped when mu = 0.
template <SlipReset kReset = SlipReset::reciprocal>
inline void frictional_part(const ContactGeometry& g, double vn, double kt, double gt, double mu, double fn, double* h,
                            double dt, double& dissipated, double t[3]) noexcept {
  double hs[kCundallStrackHistory] = {h[0], h[1], h[2], h[3]}, ts[3], d = 0;
  cundall_strack<kReset>(g, vn, kt, gt, mu * fn, hs, dt, d, ts);
  const bool on = mu > 0;
  for (int q = 0; q < kCundallStrackHistory; ++q) h[q] = on ? hs[q] : h[q];
  for (int q = 0; q < 3; ++q) t[q] = on ? ts[q] : 0.0;
  dissipated += on ? d : 0.0;
}

/// Whether the history holds a spring (xi != 0; a NaN counts as one). Without one, a release
/// keeps h and adds +0: the grain-pair loop leaves such pairs apart out of the law.
inline bool cundall_strack_has_spring(const double* h) noexcept { return (h[0] != 0) | (h[1] != 0) | (h[2] != 0); }

/// The contact opened: the spring's stored energy 1/2 k_t |xi|^2 goes with it (booked as
/// dissipated), the history is zeroed.
inline void cundall_strack_release(double* h, double& dissipated) noexcept {
  // selects, not a branch (the grain-pair loop vectorises); no spring: adds 0, keeps h
  const bool spring = cundall_strack_has_spring(h);
  dissipated += spring ? 0.5 * h[3] * (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]) : 0.0;
  for (int q = 0; q < kCundallStrackHistory; ++q) h[q] = spring ? 0.0 : h[q];
}

/// Energy (J) stored in a spring of stiffness kt: added to `e`.
inline void cundall_strack_energy(double kt, const double* h, double& e) noexcept {
  e += 0.5 * kt * (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
}

}  // namespace tx::sim::contact
