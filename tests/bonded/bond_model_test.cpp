// Bond model: the in-plane elastic constants of a flat hexagonal sheet measured by a uniaxial
// stretch against the E, nu given to Eq. 1, objectivity under rigid rotation, and the
// consistency of forces, torques and energy.
#include "sim/bonded/bond_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "sim/bonded/bonded_lattice.hpp"

namespace {

using namespace tx::sim::bonded;
using tx::Matrix3X;

struct StretchResult {
  double force = 0;     // N, total x force on the stretched edge
  double width = 0;     // m, ny * row spacing
  double strain_y = 0;  // lateral strain in the middle of the sheet
  double strain_x = 0;  // axial strain in the middle of the sheet
  int steps = 0;
};

// Uniaxial stretch by eps along x: first and last sphere of each row held at X (1 + eps) in x,
// free in y; the rest relaxed by an explicit loop with Cundall damping until static.
StretchResult stretch_sheet(int nx, int ny, double eps, const BondStiffness& k) {
  const double s = 1e-3, r = 0.5e-3, m = 1e-6;
  const Lattice l = make_flat_hex_sheet(nx, ny, s, r);
  BondModel bm(l.bonds, l.rest_length, k);
  const Eigen::Index n = l.position.cols();
  Matrix3X x = l.position, v = Matrix3X::Zero(3, n), w = Matrix3X::Zero(3, n);
  std::vector<char> held(static_cast<std::size_t>(n), 0);
  for (int j = 0; j < ny; ++j) {
    held[static_cast<std::size_t>(j * nx)] = 1;
    held[static_cast<std::size_t>(j * nx + nx - 1)] = 1;
  }
  const double inertia = 0.4 * m * r * r;
  const double dt = 0.2 * std::sqrt(m / k.normal);
  const double alpha = 0.8;
  Matrix3X f = Matrix3X::Zero(3, n), tq = Matrix3X::Zero(3, n);
  auto forces = [&](double step_dt) {
    if (step_dt > 0) bm.update_shear(x, v, w, step_dt);
    f.setZero();
    tq.setZero();
    bm.add_forces(x, f, tq);
  };
  // The grips move with the affine velocity over a ramp, and so do (initially) all spheres:
  // the incremental shear springs must see the whole deformation from the unstressed lattice.
  const int ramp = 2000;
  const double grip_rate = eps / (ramp * dt);  // 1/s
  for (Eigen::Index i = 0; i < n; ++i) v(0, i) = grip_rate * l.position(0, i);
  int step_now = 0;
  auto kick = [&]() {
    for (Eigen::Index i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) {
        // held spheres: x prescribed; y free except sphere 0 (no rigid drift); z kept planar
        const bool fixed = c == 2 || (held[static_cast<std::size_t>(i)] && (c == 0 || i == 0));
        if (fixed) {
          v(c, i) = (c == 0 && held[static_cast<std::size_t>(i)] && step_now < ramp) ? grip_rate * l.position(0, i) : 0;
        } else {
          const double fd = f(c, i) * (1 - alpha * ((f(c, i) * v(c, i) > 0) - (f(c, i) * v(c, i) < 0)));
          v(c, i) += 0.5 * dt * fd / m;
        }
        const double td = tq(c, i) * (1 - alpha * ((tq(c, i) * w(c, i) > 0) - (tq(c, i) * w(c, i) < 0)));
        w(c, i) += 0.5 * dt * td / inertia;
      }
    }
  };
  forces(0);
  StretchResult out;
  const double tol = 1e-7 * k.normal * s * eps;
  for (int step = 1; step <= 200000; ++step) {
    step_now = step - 1;
    kick();
    x += dt * v;
    forces(dt);
    kick();
    out.steps = step;
    if (step > ramp && step % 200 == 0) {
      double res = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        res = std::max(res, std::abs(f(1, i)) * (i != 0));
        if (!held[static_cast<std::size_t>(i)]) res = std::max(res, std::abs(f(0, i)));
      }
      if (res < tol) break;
    }
  }
  for (int j = 0; j < ny; ++j) out.force += -f(0, j * nx + nx - 1);  // reaction needed to hold the edge
  out.width = ny * s * std::sqrt(3.0) / 2;
  // Lateral strain: slope of the y displacement over the interior rows, middle third in x.
  double sy = 0, syy = 0, su = 0, syu = 0, cnt = 0;
  for (int j = 2; j < ny - 2; ++j)
    for (int i = nx / 3; i < 2 * nx / 3; ++i) {
      const Eigen::Index id = j * nx + i;
      const double y0 = l.position(1, id), u = x(1, id) - y0;
      sy += y0;
      syy += y0 * y0;
      su += u;
      syu += y0 * u;
      cnt += 1;
    }
  out.strain_y = (cnt * syu - sy * su) / (cnt * syy - sy * sy);
  // Axial strain in the same interior region (slope of the x displacement along x).
  double sx = 0, sxx = 0, sv = 0, sxv = 0, cx = 0;
  for (int j = 2; j < ny - 2; ++j)
    for (int i = nx / 3; i < 2 * nx / 3; ++i) {
      const Eigen::Index id = j * nx + i;
      const double x0 = l.position(0, id), u = x(0, id) - x0;
      sx += x0;
      sxx += x0 * x0;
      sv += u;
      sxv += x0 * u;
      cx += 1;
    }
  out.strain_x = (cx * sxv - sx * sv) / (cx * sxx - sx * sx);
  return out;
}

TEST(BondModel, FlatHexSheetUniaxialStretchRecoversEq1Inputs) {
  const double e = 1.4e6, nu = 0.3, t = 0.3e-3, eps = 1e-3;
  const BondStiffness k = bond_stiffness(e, nu, t, LatticeArrangement::hexagonal);
  const StretchResult narrow = stretch_sheet(20, 16, eps, k);
  const StretchResult wide = stretch_sheet(20, 32, eps, k);
  // Raw: the tributary width ny x row spacing; differential: two widths cancel the free-edge rows.
  const double e_raw = wide.force / (wide.width * t) / eps;
  const double e_diff = (wide.force - narrow.force) / ((wide.width - narrow.width) * t) / eps;
  const double nu_meas = -wide.strain_y / eps;
  std::printf(
      "[sheet stretch] E input %.4g Pa: measured %.5g (raw, 20x32, %+.2f %%), %.5g (differential "
      "32-16 rows, %+.2f %%); nu input %.3f: measured %.4f (%d + %d steps)\n",
      e, e_raw, 100 * (e_raw / e - 1), e_diff, 100 * (e_diff / e - 1), nu, nu_meas, narrow.steps, wide.steps);
  EXPECT_NEAR(e_raw / e, 1, 0.05);
  EXPECT_NEAR(e_diff / e, 1, 0.02);
  EXPECT_NEAR(nu_meas, nu, 0.01);
  // The interior strain is the imposed one: the grips do not disturb the middle of the sheet.
  EXPECT_NEAR(wide.strain_x / eps, 1, 1e-3);
}

TEST(BondModel, CentralForceSheetHasPoissonRatioOneThird) {
  // nu = 1/3 gives k_s = 0: a pure central-force triangular lattice, whose nu is exactly 1/3.
  const double e = 1.4e6, t = 0.3e-3, eps = 1e-3;
  const BondStiffness k = bond_stiffness(e, 1.0 / 3.0, t, LatticeArrangement::hexagonal);
  const StretchResult res = stretch_sheet(16, 20, eps, k);
  EXPECT_NEAR(-res.strain_y / eps, 1.0 / 3.0, 0.01);
}

TEST(BondModel, RigidRotationWithSpinningSpheresLeavesNoShear) {
  // Two bonded spheres rotating rigidly about z (spheres spinning with the pair): v_rel = 0.
  Eigen::Matrix<std::int64_t, 2, Eigen::Dynamic> bonds(2, 1);
  bonds << 0, 1;
  Eigen::VectorXd l0(1);
  l0 << 2e-3;
  BondModel bm(bonds, l0, BondStiffness{300, 30});
  Matrix3X x(3, 2), v(3, 2), w(3, 2);
  const double omega = 5.0, dt = 1e-5;
  x << 0, 2e-3, 0, 0, 0, 0;
  for (int step = 0; step < 2000; ++step) {
    const double a = omega * dt * step;
    x.col(0) = Eigen::Vector3d::Zero();
    x.col(1) = 2e-3 * Eigen::Vector3d(std::cos(a), std::sin(a), 0);
    v.col(0).setZero();
    v.col(1) = Eigen::Vector3d(0, 0, omega).cross(Eigen::Vector3d(x.col(1)));
    w.col(0) = w.col(1) = Eigen::Vector3d(0, 0, omega);
    bm.update_shear(x, v, w, dt);
  }
  EXPECT_LT(bm.shear().norm(), 1e-15);
  // Without the spin the same relative velocity shears the bond by v_t dt per step.
  BondModel still(bonds, l0, BondStiffness{300, 30});
  w.setZero();
  for (int step = 0; step < 100; ++step) still.update_shear(x, v, w, dt);
  EXPECT_NEAR(still.shear().norm(), 100 * dt * omega * 2e-3, 1e-9);
}

TEST(BondModel, ForcesAndTorquesDoWorkEqualToMinusTheEnergyChange) {
  // Random bonded triangle moving with random velocities and spins: the power of the bond
  // forces and torques, integrated, equals minus the change of the stored energy.
  Eigen::Matrix<std::int64_t, 2, Eigen::Dynamic> bonds(2, 3);
  bonds << 0, 1, 2, 1, 2, 0;
  Matrix3X x(3, 3);
  x << 0, 2e-3, 1e-3, 0, 0, 1.7e-3, 0, 0, 0;
  Eigen::VectorXd l0(3);
  for (int b = 0; b < 3; ++b) l0(b) = (x.col(bonds(1, b)) - x.col(bonds(0, b))).norm();
  BondModel bm(bonds, l0, BondStiffness{300, 40});
  std::mt19937 rng(7);
  std::normal_distribution<double> nd(0, 1);
  Matrix3X v(3, 3), w(3, 3);
  for (int i = 0; i < 3; ++i) {
    v.col(i) = 1e-3 * Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
    w.col(i) = 1.0 * Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
  }
  const double dt = 1e-5;
  Matrix3X f = Matrix3X::Zero(3, 3), tq = Matrix3X::Zero(3, 3);
  bm.add_forces(x, f, tq);
  const double e0 = bm.elastic_energy();
  double work = 0;
  for (int step = 0; step < 1000; ++step) {
    // midpoint rule: forces at the midpoint of the step
    const Matrix3X fprev = f, tprev = tq;
    x += dt * v;
    bm.update_shear(x, v, w, dt);
    f.setZero();
    tq.setZero();
    bm.add_forces(x, f, tq);
    work += 0.5 * dt * (((f + fprev).cwiseProduct(v)).sum() + ((tq + tprev).cwiseProduct(w)).sum());
  }
  const double de = bm.elastic_energy() - e0;
  ASSERT_GT(std::abs(de), 1e-12);
  EXPECT_NEAR(work / -de, 1, 2e-3);
  // Pair forces are equal and opposite per bond: total force zero; total moment about the
  // origin (forces at the midpoints plus torques) zero.
  EXPECT_LT(f.rowwise().sum().norm(), 1e-12);
  Eigen::Vector3d moment = tq.rowwise().sum();
  for (int i = 0; i < 3; ++i) moment += Eigen::Vector3d(x.col(i)).cross(Eigen::Vector3d(f.col(i)));
  EXPECT_LT(moment.norm(), 1e-15);
}

}  // namespace
