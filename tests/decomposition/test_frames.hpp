#pragma once
// Synthetic frames for the decomposition tests (built here, not read from files).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <string>
#include <numbers>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "core/run.hpp"
#include "corrections/geometry.hpp"

namespace tx::test {

inline void push(ForceSet& fs, const Eigen::Vector3d& f, const Eigen::Vector3d& x, std::int64_t body,
                 std::int64_t other, const Eigen::Vector3d* branch = nullptr) {
  const Eigen::Index n = fs.force.cols();
  fs.force.conservativeResize(3, n + 1);
  fs.point.conservativeResize(3, n + 1);
  fs.force.col(n) = f;
  fs.point.col(n) = x;
  if (branch) {
    fs.branch.conservativeResize(3, n + 1);
    fs.branch.col(n) = *branch;
  }
  fs.body.push_back(body);
  fs.other.push_back(other);
}

/// Simple cubic lattice of touching spheres (radius r, spacing 2r) filling
/// [0, 2r nx] x [0, 2r ny] x [0, 2r nz] under the compression-positive stress
/// diag(sx, sy, sz): every contact normal to axis a carries sa (2r)^2. z walls are platens
/// (group 1, other 0 = bottom, 1 = top), x and y walls lateral (group 2). Static: the grain
/// resultants are the (round-off) sums of the forces on each grain.
inline Frame cubic_lattice(int nx, int ny, int nz, double r, double sx, double sy, double sz) {
  Frame f;
  const int n = nx * ny * nz;
  auto idx = [&](int i, int j, int k) { return static_cast<std::int64_t>((k * ny + j) * nx + i); };
  f.grains.position.resize(3, n);
  f.grains.velocity = Matrix3X::Zero(3, n);
  f.grains.radius = Eigen::VectorXd::Constant(n, r);
  f.grains.mass = Eigen::VectorXd::Constant(n, 1e-3);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        f.grains.position.col(idx(i, j, k)) << (2 * i + 1) * r, (2 * j + 1) * r, (2 * k + 1) * r;
        f.grains.id.push_back(idx(i, j, k));
      }
  const double ac = 4 * r * r;
  const double s[3] = {sx, sy, sz};
  const int nn[3] = {nx, ny, nz};
  ForceSet g1, g2, g3;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int ijk[3] = {i, j, k};
        const std::int64_t b = idx(i, j, k);
        const Eigen::Vector3d x = f.grains.position.col(b);
        for (int a = 0; a < 3; ++a) {
          const Eigen::Vector3d e = Eigen::Vector3d::Unit(a);
          const double F = s[a] * ac;
          if (ijk[a] + 1 < nn[a]) {  // neighbour in +a: pushes this grain in -a
            int nb[3] = {i, j, k};
            nb[a] += 1;
            const std::int64_t o = idx(nb[0], nb[1], nb[2]);
            const Eigen::Vector3d l = f.grains.position.col(o) - x;
            push(g3, -F * e, x + r * e, b, o, &l);
          }
          ForceSet& wall = a == 2 ? g1 : g2;
          if (ijk[a] == 0) push(wall, F * e, x - r * e, b, a == 2 ? 0 : -1);
          if (ijk[a] == nn[a] - 1) push(wall, -F * e, x + r * e, b, a == 2 ? 1 : -1);
        }
      }
  f.groups[ForceGroup::platen_grain] = g1;
  f.groups[ForceGroup::membrane_grain] = g2;
  f.groups[ForceGroup::grain_grain] = g3;
  Matrix3X res = Matrix3X::Zero(3, n);
  for (const ForceSet* fs : {&g1, &g2})
    for (std::size_t c = 0; c < fs->size(); ++c) res.col(fs->body[c]) += fs->force.col(static_cast<Eigen::Index>(c));
  for (std::size_t c = 0; c < g3.size(); ++c) {
    res.col(g3.body[c]) += g3.force.col(static_cast<Eigen::Index>(c));
    res.col(g3.other[c]) -= g3.force.col(static_cast<Eigen::Index>(c));
  }
  f.grain_resultant = res;
  PlatenState pl;
  pl.bottom_z = 0;
  pl.top_z = 2 * r * nz;
  pl.bottom_force = Eigen::Vector3d(0, 0, -sz * ac * nx * ny);
  pl.top_force = Eigen::Vector3d(0, 0, sz * ac * nx * ny);
  f.platens = pl;
  f.stage = Stage::shear;
  return f;
}

/// Shape of a deformed membrane: radius factor as a function of (theta, z/H).
struct MeshShape {
  double bulge = 0;                          ///< sin(pi z/H) amplitude (negative: necked)
  std::vector<std::array<double, 4>> modes;  ///< (amplitude, m (axial), n (hoop), phase)
  double jitter = 0;                         ///< random node displacement / spacing (interior rows)
};

/// Hexagonal node mesh of a tube (rows offset by half a spacing) from z0 to z0 + H, end rows
/// circles of radius r_end centred at (cx, cy); outward triangles (right-hand rule).
inline MembraneState hex_tube(int n_theta, int n_rows, double r_end, double H, double z0, double cx, double cy,
                              const MeshShape& shape, std::mt19937& rng) {
  MembraneState m;
  m.kind = MembraneKind::faceted;
  const int nz = n_rows - 1;
  m.node_position.resize(3, n_theta * n_rows);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double h = std::numbers::pi / n_theta;
  for (int k = 0; k < n_rows; ++k) {
    const double zeta = static_cast<double>(k) / nz;
    for (int i = 0; i < n_theta; ++i) {
      double theta = 2 * h * i + (k % 2) * h;
      double z = z0 + zeta * H;
      double radius = r_end;
      if (k > 0 && k < nz) {
        double factor = 1 + shape.bulge * std::sin(std::numbers::pi * zeta);
        for (const auto& md : shape.modes)
          factor += md[0] * std::sin(md[1] * std::numbers::pi * zeta) * std::cos(md[2] * theta + md[3]);
        radius *= factor;
        theta += shape.jitter * h * u(rng);
        z += shape.jitter * (H / nz) * 0.5 * u(rng);
        radius += shape.jitter * r_end * h * u(rng);
      }
      m.node_position.col(k * n_theta + i) << cx + radius * std::cos(theta), cy + radius * std::sin(theta), z;
      m.node_ring.push_back(k == 0 ? 0 : (k == nz ? 1 : -1));
    }
  }
  auto id = [&](int k, int i) { return static_cast<std::int64_t>(k * n_theta + (i % n_theta)); };
  m.facets.resize(3, 2 * n_theta * nz);
  Eigen::Index t = 0;
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < n_theta; ++i) {
      if (k % 2 == 0) {
        m.facets.col(t++) << id(k, i), id(k, i + 1), id(k + 1, i);
        m.facets.col(t++) << id(k, i + 1), id(k + 1, i + 1), id(k + 1, i);
      } else {
        m.facets.col(t++) << id(k, i), id(k + 1, i + 1), id(k + 1, i);
        m.facets.col(t++) << id(k, i), id(k, i + 1), id(k + 1, i + 1);
      }
    }
  return m;
}

/// Unique undirected edges of a triangle mesh (the bonds of a hexagonal lattice).
inline Eigen::Matrix<std::int64_t, 2, Eigen::Dynamic> mesh_edges(const corrections::TriangleIndex& tri) {
  std::set<std::pair<std::int64_t, std::int64_t>> e;
  for (Eigen::Index t = 0; t < tri.cols(); ++t)
    for (int k = 0; k < 3; ++k) {
      std::int64_t a = tri(k, t), b = tri((k + 1) % 3, t);
      e.insert({std::min(a, b), std::max(a, b)});
    }
  Eigen::Matrix<std::int64_t, 2, Eigen::Dynamic> out(2, static_cast<Eigen::Index>(e.size()));
  Eigen::Index c = 0;
  for (const auto& [a, b] : e) out.col(c++) << a, b;
  return out;
}

/// A number for RecordProperty in scientific notation.
inline std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3e", v);
  return buf;
}

/// Relative difference max|a - b| / scale.
inline double rel(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, double scale) {
  return (a - b).cwiseAbs().maxCoeff() / scale;
}

}  // namespace tx::test
