#include "sim/bonded/bonded_lattice.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "core/error.hpp"
#include "core/line_reader.hpp"
#include "sim/errors.hpp"

namespace tx::sim::bonded {
namespace {

constexpr const char* kLocation = "[membrane]";

}  // namespace

BondStiffness bond_stiffness(double youngs_modulus, double poisson_ratio, double thickness,
                             LatticeArrangement arrangement) {
  if (!(youngs_modulus > 0))
    throw ParameterError("membrane.youngs_modulus", "membrane.youngs_modulus = " + format_significant(youngs_modulus) +
                                                        " Pa: must be > 0 (E, Eq. 1)");
  if (!(thickness > 0))
    throw ParameterError("membrane.thickness", "membrane.thickness = " + format_significant(thickness) +
                                                   " m: must be > 0 (membrane thickness t, Eq. 1)");
  const double et = youngs_modulus * thickness;
  if (arrangement == LatticeArrangement::square) {
    if (!(poisson_ratio > -1 && poisson_ratio < 0.5))
      throw ParameterError("membrane.poisson_ratio",
                           "membrane.poisson_ratio = " + format_significant(poisson_ratio) + ": must be in (-1, 0.5)");
    return {et, et / (1 + poisson_ratio)};
  }
  // k_s < 0 for nu > 1/3 makes the lattice unstable: a central-force lattice (nu = 1/3) is the limit.
  if (!(poisson_ratio > -1 && poisson_ratio <= 1.0 / 3.0 + 1e-12))
    throw ParameterError("membrane.poisson_ratio", "membrane.poisson_ratio = " + format_significant(poisson_ratio) +
                                                       ": must be in (-1, 1/3] for a hexagonal bonded lattice "
                                                       "(Eq. 1 gives k_s < 0 above 1/3)");
  const double s3 = std::sqrt(3.0);
  const double nu = poisson_ratio;
  return {et / (s3 * (1 - nu)), std::max(0.0, et * (1 - 3 * nu) / (s3 * (1 - nu * nu)))};  // Eq. 1
}

namespace {

// Collects bonds and triangles as vectors, then packs them into the lattice.
struct Builder {
  std::vector<std::array<std::int64_t, 2>> bonds;
  std::vector<std::array<std::int64_t, 3>> tris;
  void pack(Lattice& l) const {
    l.bonds.resize(2, static_cast<Eigen::Index>(bonds.size()));
    l.rest_length.resize(static_cast<Eigen::Index>(bonds.size()));
    for (std::size_t b = 0; b < bonds.size(); ++b) {
      const Eigen::Index k = static_cast<Eigen::Index>(b);
      l.bonds(0, k) = bonds[b][0];
      l.bonds(1, k) = bonds[b][1];
      l.rest_length(k) = (l.position.col(bonds[b][1]) - l.position.col(bonds[b][0])).norm();
    }
    l.triangles.resize(3, static_cast<Eigen::Index>(tris.size()));
    for (std::size_t t = 0; t < tris.size(); ++t)
      for (int a = 0; a < 3; ++a) l.triangles(a, static_cast<Eigen::Index>(t)) = tris[t][a];
    l.tributary_area = Eigen::VectorXd::Zero(l.position.cols());
    const Matrix3X av = triangle_area_vectors(l, l.position);
    for (Eigen::Index t = 0; t < l.triangles.cols(); ++t)
      for (int a = 0; a < 3; ++a) l.tributary_area(l.triangles(a, t)) += av.col(t).norm() / 3;
  }
};

/// Spheres per ring: the given count, or the largest whose chord 2 rm sin(pi/n) is still >= 2 r
/// (no initial overlap); refused below 3 or when the spheres would overlap.
int ring_sphere_count(const CylinderLatticeSpec& spec, double rm) {
  const double r = spec.sphere_radius;
  const double pi = std::numbers::pi;
  int n = spec.per_ring;
  if (n == 0) {
    if (r >= rm)
      throw ParameterError("membrane.sphere_radius",
                           "membrane.sphere_radius = " + format_significant(r) + " m: too large for the sample");
    n = static_cast<int>(std::floor(pi / std::asin(r / rm) + 1e-9));
  }
  if (n < 3)
    throw ParameterError("membrane.nodes_per_layer",
                         "membrane.nodes_per_layer = " + format_significant(n) + ": need at least 3 spheres per ring");
  const double chord = 2 * rm * std::sin(pi / n);
  if (chord < 2 * r * (1 - 1e-9))
    throw ParameterError("membrane.nodes_per_layer",
                         "membrane.nodes_per_layer = " + std::to_string(n) + ": spheres of radius " +
                             format_significant(r) + " m would overlap (at most " +
                             std::to_string(static_cast<int>(std::floor(pi / std::asin(std::min(1.0, r / rm))))) +
                             " fit without overlap)");
  return n;
}

}  // namespace

Lattice make_cylinder_lattice(const CylinderLatticeSpec& spec) {
  const double r = spec.sphere_radius;
  if (!(r > 0))
    throw ParameterError("membrane.sphere_radius",
                         "membrane.sphere_radius = " + format_significant(r) + " m: must be > 0");
  if (!(spec.sample_radius > 0))
    throw ParameterError("sample.diameter",
                         "sample radius = " + format_significant(spec.sample_radius) + " m: must be > 0");
  const double height = spec.top_z - spec.bottom_z;
  if (!(height > 0))
    throw ParameterError("sample.height", "sample height = " + format_significant(height) + " m: must be > 0");
  const bool hex = spec.arrangement == LatticeArrangement::hexagonal;
  const double rm = spec.sample_radius + r;  // centres: the spheres' inner side touches the sample
  const double pi = std::numbers::pi;
  const int n = ring_sphere_count(spec, rm);
  const double chord = 2 * rm * std::sin(pi / n);
  // Ring spacing: equilateral for hexagonal (chord sqrt(3)/2), square otherwise; never below it.
  const double ideal_dz = hex ? chord * std::sqrt(3.0) / 2 : chord;
  int rings = spec.rings;
  if (rings == 0) rings = static_cast<int>(std::floor(height / ideal_dz + 1e-9)) + 1;
  if (rings < 3) {
    if (spec.rings == 0)  // derived: the user wrote the sphere size, not the ring count
      throw ParameterError("membrane.sphere_radius",
                           "membrane.sphere_radius = " + format_significant(r) + " m: only " + std::to_string(rings) +
                               " rings fit along the height " + format_significant(height) +
                               " m; need at least 3 (two attached to the platens and one free): smaller spheres");
    throw ParameterError("membrane.rings", "membrane.rings = " + std::to_string(rings) +
                                               ": need at least 3 rings (two attached to the platens and one free)");
  }
  const double dz = height / (rings - 1);
  // Shortest inter-ring bond: vertical (square) or diagonal (hexagonal, half-angle chord).
  const double half_chord = 2 * rm * std::sin(pi / (2 * n));
  const double inter = hex ? std::sqrt(half_chord * half_chord + dz * dz) : dz;
  if (inter < 2 * r * (1 - 1e-9))
    throw ParameterError("membrane.rings",
                         "membrane.rings = " + std::to_string(rings) + ": rings " + format_significant(dz) +
                             " m apart make spheres of radius " + format_significant(r) + " m overlap (at most " +
                             std::to_string(static_cast<int>(std::floor(height / ideal_dz + 1e-9)) + 1) +
                             " rings fit)");

  Lattice l;
  l.arrangement = spec.arrangement;
  l.per_ring = n;
  l.rings = rings;
  l.centre_radius = rm;
  const Eigen::Index count = static_cast<Eigen::Index>(n) * rings;
  l.position.resize(3, count);
  l.radius = Eigen::VectorXd::Constant(count, r);
  l.ring.assign(static_cast<std::size_t>(count), -1);
  auto id = [n](int i, int j) -> std::int64_t { return static_cast<std::int64_t>(j) * n + ((i % n) + n) % n; };
  for (int j = 0; j < rings; ++j) {
    // The end rings lie exactly in the platen planes, so the closed surface is exact.
    const double z = j == rings - 1 ? spec.top_z : spec.bottom_z + j * dz;
    const double shift = (hex && (j % 2 == 1)) ? 0.5 : 0.0;
    for (int i = 0; i < n; ++i) {
      const double th = 2 * pi * (i + shift) / n;
      l.position.col(id(i, j)) = Eigen::Vector3d(rm * std::cos(th), rm * std::sin(th), z);
      if (j == 0) l.ring[static_cast<std::size_t>(id(i, j))] = 0;
      if (j == rings - 1) l.ring[static_cast<std::size_t>(id(i, j))] = 1;
    }
  }
  Builder b;
  for (int j = 0; j < rings; ++j) {
    const bool attached_ring = j == 0 || j == rings - 1;
    for (int i = 0; i < n; ++i) {
      // Bonds between two spheres of one attached ring never change length: left out.
      if (!attached_ring) b.bonds.push_back({id(i, j), id(i + 1, j)});
      if (j == rings - 1) continue;
      if (!hex) {
        b.bonds.push_back({id(i, j), id(i, j + 1)});
        b.tris.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        b.tris.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      } else if (j % 2 == 0) {  // ring j+1 is shifted by +1/2: (i, j+1) sits between (i, j) and (i+1, j)
        b.bonds.push_back({id(i, j), id(i, j + 1)});
        b.bonds.push_back({id(i, j), id(i - 1, j + 1)});
        b.tris.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
        b.tris.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
      } else {  // ring j is the shifted one: (i, j) sits between (i, j+1) and (i+1, j+1)
        b.bonds.push_back({id(i, j), id(i, j + 1)});
        b.bonds.push_back({id(i, j), id(i + 1, j + 1)});
        b.tris.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        b.tris.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      }
    }
  }
  b.pack(l);
  return l;
}

Lattice make_flat_hex_sheet(int nx, int ny, double spacing, double sphere_radius) {
  if (nx < 2 || ny < 2) throw InputError(kLocation, "flat sheet: need at least 2 x 2 spheres");
  Lattice l;
  const Eigen::Index count = static_cast<Eigen::Index>(nx) * ny;
  l.position.resize(3, count);
  l.radius = Eigen::VectorXd::Constant(count, sphere_radius);
  l.ring.assign(static_cast<std::size_t>(count), -1);
  const double h = spacing * std::sqrt(3.0) / 2;
  auto id = [nx](int i, int j) -> std::int64_t { return static_cast<std::int64_t>(j) * nx + i; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      l.position.col(id(i, j)) = Eigen::Vector3d((i + (j % 2 == 1 ? 0.5 : 0.0)) * spacing, j * h, 0.0);
  Builder b;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      if (i + 1 < nx) b.bonds.push_back({id(i, j), id(i + 1, j)});
      if (j + 1 == ny) continue;
      b.bonds.push_back({id(i, j), id(i, j + 1)});
      if (j % 2 == 0) {
        if (i > 0) b.bonds.push_back({id(i, j), id(i - 1, j + 1)});
        if (i + 1 < nx) {
          b.tris.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
          b.tris.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
        }
      } else {
        if (i + 1 < nx) {
          b.bonds.push_back({id(i, j), id(i + 1, j + 1)});
          b.tris.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
          b.tris.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
      }
    }
  }
  b.pack(l);
  return l;
}

Matrix3X triangle_area_vectors(const Lattice& lattice, const Matrix3X& x) {
  Matrix3X a(3, lattice.triangles.cols());
  for (Eigen::Index t = 0; t < lattice.triangles.cols(); ++t) {
    const Eigen::Vector3d x1 = x.col(lattice.triangles(0, t));
    const Eigen::Vector3d e1 = x.col(lattice.triangles(1, t)) - x1;
    const Eigen::Vector3d e2 = x.col(lattice.triangles(2, t)) - x1;
    a.col(t) = 0.5 * e1.cross(e2);
  }
  return a;
}

double ring_polygon_area(const Lattice& lattice, const Matrix3X& x, int ring) {
  const int n = lattice.per_ring;
  double twice = 0;  // shoelace, counter-clockwise (increasing theta) positive
  for (int i = 0; i < n; ++i) {
    const Eigen::Index a = static_cast<Eigen::Index>(ring) * n + i;
    const Eigen::Index b = static_cast<Eigen::Index>(ring) * n + (i + 1) % n;
    twice += x(0, a) * x(1, b) - x(0, b) * x(1, a);
  }
  return 0.5 * twice;
}

double enclosed_volume(const Lattice& lattice, const Matrix3X& x) {
  if (lattice.rings < 2) throw InternalError("enclosed_volume: not a cylinder lattice");
  double six_v = 0;
  for (Eigen::Index t = 0; t < lattice.triangles.cols(); ++t) {
    const Eigen::Vector3d x1 = x.col(lattice.triangles(0, t));
    const Eigen::Vector3d x2 = x.col(lattice.triangles(1, t));
    const Eigen::Vector3d x3 = x.col(lattice.triangles(2, t));
    six_v += x1.dot(x2.cross(x3));
  }
  const Eigen::Index top0 = static_cast<Eigen::Index>(lattice.rings - 1) * lattice.per_ring;
  const double zb = x(2, 0), zt = x(2, top0);
  // Caps: (1/3) x.n A with n = -e_z at the bottom, +e_z at the top.
  return six_v / 6 +
         (zt * ring_polygon_area(lattice, x, lattice.rings - 1) - zb * ring_polygon_area(lattice, x, 0)) / 3;
}

Matrix3X inner_surface_points(const Lattice& lattice, const Matrix3X& x) {
  Matrix3X normal = Matrix3X::Zero(3, x.cols());
  const Matrix3X av = triangle_area_vectors(lattice, x);
  for (Eigen::Index t = 0; t < lattice.triangles.cols(); ++t)
    for (int a = 0; a < 3; ++a) normal.col(lattice.triangles(a, t)) += av.col(t);
  Matrix3X y = x;
  const int n = lattice.per_ring;
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    Eigen::Vector3d nv = normal.col(i);
    if (lattice.ring[static_cast<std::size_t>(i)] >= 0 && n > 0) {
      // End rings stay in the platen planes: offset along the in-plane normal of the ring polygon.
      const Eigen::Index base = (i / n) * n, k = i - base;
      const Eigen::Vector3d t = x.col(base + (k + 1) % n) - x.col(base + (k + n - 1) % n);
      nv = Eigen::Vector3d(t.y(), -t.x(), 0);
    }
    const double len = nv.norm();
    if (len > 0) y.col(i) -= lattice.radius(i) * nv / len;
  }
  return y;
}

double triangle_gap_diameter(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                             double sphere_radius) {
  const std::array<Eigen::Vector3d, 3> v{a, b, c};
  auto nearest = [&v](const Eigen::Vector3d& p) {
    return std::min({(p - v[0]).norm(), (p - v[1]).norm(), (p - v[2]).norm()});
  };
  double best = 0;
  // The maximum of the distance to the nearest vertex over the triangle lies at the Voronoi
  // vertex (circumcentre) if inside, else where a perpendicular bisector crosses an edge.
  const Eigen::Vector3d ab = b - a, ac = c - a;
  const Eigen::Vector3d nrm = ab.cross(ac);
  const double n2 = nrm.squaredNorm();
  if (n2 > 0) {
    const Eigen::Vector3d cc = a + (ac.squaredNorm() * nrm.cross(ab) + ab.squaredNorm() * ac.cross(nrm)) / (2 * n2);
    // Inside test: the sub-triangle area vectors all point along nrm.
    const bool inside = (b - cc).cross(c - cc).dot(nrm) >= 0 && (c - cc).cross(a - cc).dot(nrm) >= 0 &&
                        (a - cc).cross(b - cc).dot(nrm) >= 0;
    if (inside) best = nearest(cc);
  }
  for (int u = 0; u < 3; ++u) {
    const int w = (u + 1) % 3;
    const Eigen::Vector3d m = v[w] - v[u];
    const double c0 = v[w].squaredNorm() - v[u].squaredNorm();  // bisector: 2 p.m = c0
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3d p0 = v[e], d = v[(e + 1) % 3] - v[e];
      const double den = 2 * d.dot(m);
      if (den == 0) continue;
      const double s = (c0 - 2 * p0.dot(m)) / den;
      if (s < 0 || s > 1) continue;
      best = std::max(best, nearest(p0 + s * d));
    }
  }
  return 2 * (best - sphere_radius);
}

}  // namespace tx::sim::bonded
