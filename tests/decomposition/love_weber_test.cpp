// Love-Weber sums (paper Eqs. 2-3) on a static lattice with known loads.
#include "corrections/love_weber.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/error.hpp"

#include "corrections/decomp_frame.hpp"
#include "test_frames.hpp"

namespace tx::corrections {
namespace {

using test::rel;

constexpr double kR = 1e-3;
constexpr double kSx = 60e3, kSy = 80e3, kSz = 150e3;  // Pa, compression positive

Frame rotated(const Frame& f, const Eigen::Matrix3d& Q) {
  Frame g = f;
  g.grains.position = Q * f.grains.position;
  for (auto& [grp, fs] : g.groups) {
    fs.force = Q * fs.force;
    fs.point = Q * fs.point;
    if (fs.branch.cols() > 0) fs.branch = Q * fs.branch;
  }
  *g.grain_resultant = Q * *f.grain_resultant;
  return g;
}

TEST(LoveWeber, StaticLatticeEq2Eq3AndAppliedStressAgree) {
  const int nx = 5, ny = 4, nz = 7;
  const double V = 8 * kR * kR * kR * nx * ny * nz;
  const Eigen::Matrix3d Q = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3d applied = Q * Eigen::Vector3d(kSx, kSy, kSz).asDiagonal() * Q.transpose();
  const Frame f = rotated(test::cubic_lattice(nx, ny, nz, kR, kSx, kSy, kSz), Q);
  const ForceSet& g1 = f.groups.at(ForceGroup::platen_grain);
  const ForceSet& g2 = f.groups.at(ForceGroup::membrane_grain);
  const BoundarySum b1 = boundary_sum(g1, f.grains.position);
  const BoundarySum b2 = boundary_sum(g2, f.grains.position);
  const Eigen::Matrix3d I3 = internal_sum(f.groups.at(ForceGroup::grain_grain));
  const Eigen::Matrix3d Rp = resultant_sum(*f.grain_resultant, f.grains.position, Eigen::VectorXd(), std::nullopt);
  const double scale = kSz;
  // Eq. 2 at the contact points is the applied stress.
  EXPECT_LT(rel(to_stress(b1.at_points + b2.at_points, V), applied, scale), 1e-12);
  // Eq. 2 without the r-term equals Eq. 3 (contacts + resultants).
  EXPECT_LT(rel(to_stress(b1.at_centres + b2.at_centres, V), to_stress(I3 + Rp, V), scale), 1e-12);
  // Eq. 3 plus the r-term of Eq. 2 is the applied stress again.
  EXPECT_LT(rel(to_stress(I3 + Rp + b1.r_term + b2.r_term, V), applied, scale), 1e-12);
  // at_points = at_centres + r_term
  EXPECT_LT(rel(b1.at_points, b1.at_centres + b1.r_term, scale * V), 1e-12);
  // The internal form alone misses the outer half-contacts: exactly (n-1)/n of the applied stress.
  const Eigen::Matrix3d expect_i3 =
      Q * Eigen::Vector3d(kSx * (nx - 1.0) / nx, kSy * (ny - 1.0) / ny, kSz * (nz - 1.0) / nz).asDiagonal() *
      Q.transpose();
  EXPECT_LT(rel(to_stress(I3, V), expect_i3, scale), 1e-12);
}

TEST(LoveWeber, DecomposeLatticeClosesEq4AndMeasuresTheAppliedLoads) {
  const int nx = 6, ny = 6, nz = 10;
  Frame f = test::cubic_lattice(nx, ny, nz, kR, kSx, kSy, kSz);
  RunMeta meta;
  meta.confining_pressure = kSx;
  FrameGeometry geo;
  geo.height = 2 * kR * nz;
  geo.volume = 8 * kR * kR * kR * nx * ny * nz;
  const FrameDecomposition d = decompose_frame(f, meta, geo);
  ASSERT_TRUE(d.eq4.residual);
  EXPECT_LT(d.eq4.residual_norm / kSz, 1e-12);
  EXPECT_NEAR(d.eq4.residual_fraction, d.eq4.residual_norm / kSx, 1e-30);
  // left side of Eq. 4 (grain centres) = (n-1)/n... plus the resultant (zero) -> Eq. 3.
  EXPECT_NEAR((*d.eq4.left)(2, 2), kSz * (nz - 1.0) / nz, 1e-12 * kSz);
  // Eq. 2 at contact points + r-term bookkeeping
  const Eigen::Matrix3d full = d.boundary.at(ForceGroup::platen_grain) + d.boundary.at(ForceGroup::membrane_grain);
  EXPECT_NEAR(full(0, 0), kSx, 1e-12 * kSz);
  EXPECT_NEAR(full(1, 1), kSy, 1e-12 * kSz);
  EXPECT_NEAR(full(2, 2), kSz, 1e-12 * kSz);
  // Platen (group 1) r-term: exactly sz / nz (outer half contacts in z).
  EXPECT_NEAR(d.boundary_r_term.at(ForceGroup::platen_grain)(2, 2), kSz / nz, 1e-12 * kSz);
  // As measured: platen force over A = V/H gives sz; sigma_rad = p.
  EXPECT_NEAR(d.measured_inv.sigma_ax, kSz, 1e-9);
  EXPECT_EQ(d.measured_inv.sigma_rad, kSx);
  EXPECT_NEAR(d.measured_inv.q, kSz - kSx, 1e-9);
  // Internal invariants from Eq. 3.
  const double ax = kSz * (nz - 1.0) / nz, rad = 0.5 * (kSx * (nx - 1.0) / nx + kSy * (ny - 1.0) / ny);
  EXPECT_NEAR(d.internal_inv.q, ax - rad, 1e-9);
  EXPECT_NEAR(d.internal_inv.p, (ax + 2 * rad) / 3, 1e-9);
  EXPECT_NEAR(d.internal_inv.phi, std::asin((ax - rad) / (ax + rad)), 1e-14);
  EXPECT_NEAR(d.delta_q, (ax - rad) - (kSz - kSx), 1e-9);
  // Without membrane groups Eqs. 5-6 are absent, not zero.
  EXPECT_FALSE(d.eq5.left);
  EXPECT_FALSE(d.eq6.right);
  EXPECT_TRUE(std::isnan(d.eq5.residual_norm));
  EXPECT_FALSE(d.notes.empty());
}

TEST(LoveWeber, ResultantTermSubtractsTheWeight) {
  Matrix3X F(3, 2), x(3, 2);
  F << 1, 2, 3, 4, 5, 6;
  x << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  Eigen::VectorXd m(2);
  m << 2.0, 3.0;
  const Eigen::Vector3d g(0, 0, -9.81);
  const Eigen::Matrix3d s = resultant_sum(F, x, m, g);
  Eigen::Matrix3d expect = Eigen::Matrix3d::Zero();
  for (int p = 0; p < 2; ++p) expect += (F.col(p) - m(p) * g) * x.col(p).transpose();
  EXPECT_LT((s - expect).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_NEAR(s(2, 0), 5 * 0.1 + 6 * 0.2 + 9.81 * (2 * 0.1 + 3 * 0.2), 1e-14);  // columns (1,3,5), (2,4,6)
}

TEST(LoveWeber, PairGroupWithoutBranchIsRejected) {
  Frame f = test::cubic_lattice(2, 2, 2, kR, 1, 1, 1);
  f.groups.at(ForceGroup::grain_grain).branch.resize(3, 0);
  FrameGeometry geo;
  geo.height = 4 * kR;
  geo.volume = 64 * kR * kR * kR;
  try {
    decompose_frame(f, RunMeta{}, geo);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("grain_grain: branch vectors missing"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tx::corrections
