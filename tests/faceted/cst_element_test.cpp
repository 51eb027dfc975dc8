// CST element: patch test (uniform in-plane strain -> exact plane-stress SVK stress and zero
// interior nodal force), rigid-body invariance, wrinkling law, energy consistency.
#include "sim/faceted/cst_element.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "sim/faceted/faceted_mesh.hpp"

namespace {

using tx::sim::faceted::CstMaterial;
using tx::sim::faceted::CstReference;
using tx::sim::faceted::CstResult;
using tx::sim::faceted::CstState;
using tx::sim::faceted::cst_evaluate;
using tx::sim::faceted::cst_reference;
using tx::sim::faceted::svk_plane_stress;

// A flat, irregular mesh of the unit square in the z = 0 plane: a 5 x 5 grid of nodes with the
// interior nodes jittered, each cell split along a random diagonal.
struct FlatMesh {
  std::vector<Eigen::Vector3d> x;
  std::vector<std::array<int, 3>> tri;
  std::vector<bool> interior;
};

FlatMesh flat_mesh() {
  FlatMesh m;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.08, 0.08);
  const int n = 5;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const bool in = i > 0 && j > 0 && i < n - 1 && j < n - 1;
      Eigen::Vector3d p(0.25 * i, 0.25 * j, 0);
      if (in) p += Eigen::Vector3d(jitter(rng), jitter(rng), 0);
      m.x.push_back(p);
      m.interior.push_back(in);
    }
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i, b = a + 1, c = a + n, d = c + 1;
      if ((i + j) % 2 == 0) {
        m.tri.push_back({a, b, d});
        m.tri.push_back({a, d, c});
      } else {
        m.tri.push_back({a, b, c});
        m.tri.push_back({b, d, c});
      }
    }
  return m;
}

double rel(const Eigen::Matrix2d& got, const Eigen::Matrix2d& want) { return (got - want).norm() / want.norm(); }

TEST(CstElement, PatchTestGivesExactPlaneStressInEveryElement) {
  const FlatMesh m = flat_mesh();
  CstMaterial mat{1.4e6, 0.3, 0.3e-3, /*wrinkling=*/false, 0};
  // Uniform in-plane deformation x = A X (2-D part), then a large rigid rotation + translation.
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  a.topLeftCorner<2, 2>() << 1.05, 0.02, -0.01, 0.97;
  const Eigen::Matrix3d q = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d shift(0.3, -2, 5);
  const Eigen::Matrix2d c2 = a.topLeftCorner<2, 2>().transpose() * a.topLeftCorner<2, 2>();
  const Eigen::Matrix2d e_global = 0.5 * (c2 - Eigen::Matrix2d::Identity());
  std::vector<Eigen::Vector3d> x;
  for (const auto& p : m.x) x.push_back(q * (a * p) + shift);
  std::vector<Eigen::Vector3d> f(m.x.size(), Eigen::Vector3d::Zero());
  double max_force = 0;
  for (const auto& t : m.tri) {
    const CstReference ref = cst_reference(m.x[t[0]], m.x[t[1]], m.x[t[2]]);
    const CstResult r = cst_evaluate(ref, mat, x[t[0]], x[t[1]], x[t[2]]);
    // Expected Green strain in the element's local frame: Q^T E Q with Q the in-plane axes.
    const Eigen::Matrix2d qf = ref.frame.topRows<2>();
    const Eigen::Matrix2d e_local = qf.transpose() * e_global * qf;
    const Eigen::Matrix2d s_local = svk_plane_stress(e_local, mat.youngs_modulus, mat.poisson_ratio);
    EXPECT_LT(rel(r.green_strain, e_local), 1e-12);
    EXPECT_LT(rel(r.stress, s_local), 1e-12);
    for (int k = 0; k < 3; ++k) f[t[k]] += r.node_force.col(k);
    max_force = std::max(max_force, r.node_force.norm());
  }
  // Closed-form plane stress: sigma_xx = E/(1-nu^2) (E_xx + nu E_yy) in the global axes.
  const Eigen::Matrix2d s_global = svk_plane_stress(e_global, 1.4e6, 0.3);
  const double d = 1.4e6 / (1 - 0.09);
  EXPECT_NEAR(s_global(0, 0), d * (e_global(0, 0) + 0.3 * e_global(1, 1)), 1e-9);
  EXPECT_NEAR(s_global(0, 1), 1.4e6 / 2.6 * 2 * e_global(0, 1), 1e-9);
  // Uniform stress is in equilibrium: interior nodes carry no net force.
  for (std::size_t k = 0; k < m.x.size(); ++k)
    if (m.interior[k]) {
      EXPECT_LT(f[k].norm(), 1e-12 * max_force) << "node " << k;
    }
}

TEST(CstElement, RigidBodyMotionOfCylinderMeshGivesZeroForce) {
  const auto mesh = tx::sim::faceted::build_cylinder_mesh(0.019, 0, 0.076, 12, 20);
  CstMaterial mat{1.4e6, 0.3, 0.3e-3, false, 0};
  const Eigen::Matrix3d q = Eigen::AngleAxisd(2.5, Eigen::Vector3d(-1, 0.4, 0.2).normalized()).toRotationMatrix();
  const Eigen::Vector3d shift(1, 2, 3);
  const double scale = mat.youngs_modulus * mat.thickness * 0.006;  // E t l: force of a unit strain
  for (Eigen::Index f = 0; f < mesh.facets.cols(); ++f) {
    const Eigen::Vector3d x1 = mesh.position.col(mesh.facets(0, f)), x2 = mesh.position.col(mesh.facets(1, f)),
                          x3 = mesh.position.col(mesh.facets(2, f));
    const CstReference ref = cst_reference(x1, x2, x3);
    const CstResult r = cst_evaluate(ref, mat, q * x1 + shift, q * x2 + shift, q * x3 + shift);
    ASSERT_LT(r.node_force.norm(), 1e-12 * scale) << "facet " << f;
    ASSERT_LT(std::abs(r.energy), 1e-15);
  }
}

TEST(CstElement, ForcesRotateWithTheElement) {
  // Objectivity at finite strain: f(Q x) = Q f(x).
  const Eigen::Vector3d x1(0, 0, 0), x2(1, 0, 0), x3(0.3, 0.9, 0);
  const CstReference ref = cst_reference(x1, x2, x3);
  CstMaterial mat{1e6, 0.25, 1e-3, false, 0};
  const Eigen::Vector3d y1(0.1, 0, 0.05), y2(1.3, 0.1, -0.1), y3(0.2, 1.2, 0.3);
  const CstResult r0 = cst_evaluate(ref, mat, y1, y2, y3);
  const Eigen::Matrix3d q = Eigen::AngleAxisd(-0.7, Eigen::Vector3d(0.3, 1, -0.5).normalized()).toRotationMatrix();
  const CstResult r1 = cst_evaluate(ref, mat, q * y1, q * y2, q * y3);
  const Eigen::Matrix3d want = q * r0.node_force;
  EXPECT_LT((r1.node_force - want).norm(), 1e-12 * r0.node_force.norm());
  EXPECT_NEAR(r1.energy, r0.energy, 1e-12 * r0.energy);
}

TEST(CstElement, ForceIsMinusEnergyGradient) {
  const Eigen::Vector3d x1(0, 0, 0), x2(1, 0, 0), x3(0.4, 0.8, 0);
  const CstReference ref = cst_reference(x1, x2, x3);
  for (bool wrinkling : {false, true}) {
    CstMaterial mat{2e6, 0.3, 1e-3, wrinkling, 1e-3};
    // Stretch along x, compress along y (wrinkled under the tension field).
    std::array<Eigen::Vector3d, 3> y{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1.1, 0.02, 0.01),
                                     Eigen::Vector3d(0.45, 0.7, 0.03)};
    const CstResult r = cst_evaluate(ref, mat, y[0], y[1], y[2]);
    if (wrinkling) {
      EXPECT_EQ(r.state, CstState::wrinkled);
    }
    const double h = 1e-7;
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < 3; ++k) {
        auto yp = y, ym = y;
        yp[a][k] += h, ym[a][k] -= h;
        const double dw =
            (cst_evaluate(ref, mat, yp[0], yp[1], yp[2]).energy - cst_evaluate(ref, mat, ym[0], ym[1], ym[2]).energy) /
            (2 * h);
        EXPECT_NEAR(r.node_force(k, a), -dw, 1e-6 * r.node_force.norm()) << a << "," << k;
      }
  }
}

TEST(CstElement, TensionFieldGivesUniaxialTensionAndSlack) {
  const Eigen::Vector3d x1(0, 0, 0), x2(1, 0, 0), x3(0, 1, 0);
  const CstReference ref = cst_reference(x1, x2, x3);
  CstMaterial mat{1.4e6, 0.3, 0.3e-3, true, 0};
  // Stretch 1.1 along x, 0.95 along y: SVK gives compressive S_yy -> wrinkled, S = E e1 ex ex.
  const Eigen::Vector3d y2(1.1, 0, 0), y3(0, 0.95, 0);
  const CstResult r = cst_evaluate(ref, mat, x1, y2, y3);
  ASSERT_EQ(r.state, CstState::wrinkled);
  const double e1 = 0.5 * (1.1 * 1.1 - 1);
  EXPECT_NEAR(r.stress(0, 0), 1.4e6 * e1, 1e-9 * 1.4e6 * e1);
  EXPECT_NEAR(r.stress(1, 1), 0, 1e-9);
  EXPECT_NEAR(r.energy, 0.5 * 1.4e6 * e1 * e1 * 0.5 * 0.3e-3, 1e-12);
  // Compressed both ways: slack, no force.
  const CstResult s = cst_evaluate(ref, mat, x1, Eigen::Vector3d(0.9, 0, 0), Eigen::Vector3d(0, 0.9, 0));
  EXPECT_EQ(s.state, CstState::slack);
  EXPECT_EQ(s.node_force.norm(), 0);
  // Biaxial tension: taut, plain SVK.
  const CstResult t = cst_evaluate(ref, mat, x1, Eigen::Vector3d(1.1, 0, 0), Eigen::Vector3d(0, 1.05, 0));
  EXPECT_EQ(t.state, CstState::taut);
}

}  // namespace
