#include "sim/clump/mass_properties.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace tx::sim::clump {

VolumeMoments& VolumeMoments::operator+=(const VolumeMoments& o) {
  volume += o.volume;
  first += o.first;
  second += o.second;
  return *this;
}
VolumeMoments& VolumeMoments::operator-=(const VolumeMoments& o) {
  volume -= o.volume;
  first -= o.first;
  second -= o.second;
  return *this;
}

namespace {

/// Moments along an axis: int 1, int t, int t^2 and the per-direction transverse moment
/// int x_perp^2 (each of the two directions normal to the axis) of a solid of revolution.
struct AxialMoments {
  double v = 0, t1 = 0, t2 = 0, perp = 0;
};

/// Cap of a sphere of radius R centred at t = 0: the slab t in [t0, R] (t0 in [-R, R]).
/// With rho^2 = R^2 - t^2: V = pi int rho^2, int t = pi int t rho^2, int t^2 = pi int t^2 rho^2,
/// int x^2 = int pi rho^4 / 4 (a disc's polar moment pi rho^4 / 2, halved per direction).
AxialMoments cap_moments(double radius, double t0) {
  const double r2 = radius * radius;
  const auto prim = [r2](double t) {
    const double t2 = t * t, t3 = t2 * t, t4 = t2 * t2, t5 = t4 * t;
    AxialMoments m;
    m.v = M_PI * (r2 * t - t3 / 3);
    m.t1 = M_PI * (r2 * t2 / 2 - t4 / 4);
    m.t2 = M_PI * (r2 * t3 / 3 - t5 / 5);
    m.perp = M_PI / 4 * (r2 * r2 * t - 2 * r2 * t3 / 3 + t5 / 5);
    return m;
  };
  const AxialMoments hi = prim(radius), lo = prim(std::clamp(t0, -radius, radius));
  return {hi.v - lo.v, hi.t1 - lo.t1, hi.t2 - lo.t2, hi.perp - lo.perp};
}

/// Moments about the origin of a solid of revolution about the axis through c with unit
/// direction e, t measured from c.
VolumeMoments from_axial(const AxialMoments& a, const Eigen::Vector3d& c, const Eigen::Vector3d& e) {
  VolumeMoments m;
  m.volume = a.v;
  const Eigen::Vector3d first_c = a.t1 * e;  // about c
  const Eigen::Matrix3d second_c =
      a.perp * (Eigen::Matrix3d::Identity() - e * e.transpose()) + a.t2 * e * e.transpose();
  m.first = first_c + a.v * c;
  m.second = second_c + first_c * c.transpose() + c * first_c.transpose() + a.v * c * c.transpose();
  return m;
}

bool contains(const Member& big, const Member& small) {
  return (big.centre - small.centre).norm() + small.radius <= big.radius;
}

void check_members(const std::vector<Member>& members) {
  for (std::size_t i = 0; i < members.size(); ++i) {
    const Member& s = members[i];
    if (!(s.radius > 0) || !std::isfinite(s.radius) || !s.centre.allFinite())
      throw InputError("", "clump member " + std::to_string(i) +
                               ": radius must be > 0 and finite, centre finite (radius = " + std::to_string(s.radius) +
                               ")");
  }
  if (members.empty()) throw InputError("", "a clump needs at least one member sphere");
}

}  // namespace

VolumeMoments sphere_moments(const Member& s) {
  return from_axial(cap_moments(s.radius, -s.radius), s.centre, Eigen::Vector3d::UnitZ());
}

VolumeMoments two_sphere_union_moments(const Member& a, const Member& b) {
  VolumeMoments u = sphere_moments(a);
  u += sphere_moments(b);
  const Eigen::Vector3d ab = b.centre - a.centre;
  const double d = ab.norm();
  if (d >= a.radius + b.radius) return u;  // disjoint or touching: no lens
  if (d <= std::abs(a.radius - b.radius)) return a.radius >= b.radius ? sphere_moments(a) : sphere_moments(b);
  const Eigen::Vector3d e = ab / d;
  // radical plane at t = a_plane from a's centre; lens = cap of a beyond it + cap of b before it
  const double a_plane = (d * d + a.radius * a.radius - b.radius * b.radius) / (2 * d);
  u -= from_axial(cap_moments(a.radius, a_plane), a.centre, e);
  u -= from_axial(cap_moments(b.radius, d - a_plane), b.centre, -e);
  return u;
}

std::vector<Member> drop_contained(const std::vector<Member>& members) {
  std::vector<Member> kept;
  for (std::size_t i = 0; i < members.size(); ++i) {
    bool inside = false;
    for (std::size_t j = 0; j < members.size() && !inside; ++j) {
      if (i == j || !contains(members[j], members[i])) continue;
      // equal spheres contain each other: keep the first
      inside = !contains(members[i], members[j]) || j < i;
    }
    if (!inside) kept.push_back(members[i]);
  }
  return kept;
}

namespace {

/// Adds the moments of the union's chords on the z line through (x, y), weighted by the cell
/// area of the line (side h: the midpoint rule plus the exact h^2/12 of x^2 and y^2).
void add_line(double x, double y, double h, const std::vector<const Member*>& column,
              std::vector<std::pair<double, double>>& chords, VolumeMoments& m) {
  chords.clear();
  for (const Member* s : column) {
    const double dx = x - s->centre[0], dy = y - s->centre[1], q = s->radius * s->radius - dx * dx - dy * dy;
    if (q > 0) chords.emplace_back(s->centre[2] - std::sqrt(q), s->centre[2] + std::sqrt(q));
  }
  if (chords.empty()) return;
  std::sort(chords.begin(), chords.end());
  double len = 0, z1 = 0, z2 = 0;
  double a = chords[0].first, b = chords[0].second;
  const auto close = [&]() {
    len += b - a;
    z1 += (b * b - a * a) / 2;
    z2 += (b * b * b - a * a * a) / 3;
  };
  for (std::size_t k = 1; k < chords.size(); ++k) {
    if (chords[k].first > b) {
      close();
      a = chords[k].first;
      b = chords[k].second;
    } else {
      b = std::max(b, chords[k].second);
    }
  }
  close();
  const double area = h * h, cx = h * h / 12;
  m.volume += area * len;
  m.first += area * Eigen::Vector3d(x * len, y * len, z1);
  Eigen::Matrix3d s;
  s << (x * x + cx) * len, x * y * len, x * z1, x * y * len, (y * y + cx) * len, y * z1, x * z1, y * z1, z2;
  m.second += area * s;
}

/// Sub-samples per side of a cell crossed by a member's silhouette circle.
constexpr int kEdgeSubdivision = 8;

}  // namespace

VolumeMoments union_moments_grid(const std::vector<Member>& members, int cells) {
  if (cells < 4) throw InputError("", "clump quadrature: cells = " + std::to_string(cells) + " must be >= 4");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const Member& s : members) {
    lo = lo.cwiseMin((s.centre.array() - s.radius).matrix());
    hi = hi.cwiseMax((s.centre.array() + s.radius).matrix());
  }
  const double h = std::max(hi[0] - lo[0], hi[1] - lo[1]) / cells, half_diag = h / std::sqrt(2.0);
  const int nx = static_cast<int>(std::ceil((hi[0] - lo[0]) / h)),
            ny = static_cast<int>(std::ceil((hi[1] - lo[1]) / h));
  const double hs = h / kEdgeSubdivision;
  VolumeMoments m;
  std::vector<std::pair<double, double>> chords;
  std::vector<const Member*> column;
  for (int ix = 0; ix < nx; ++ix) {
    const double x = lo[0] + (ix + 0.5) * h;
    column.clear();  // members whose x-extent meets this column of cells
    for (const Member& s : members)
      if (std::abs(x - s.centre[0]) < s.radius + h / 2) column.push_back(&s);
    for (int iy = 0; iy < ny; ++iy) {
      const double y = lo[1] + (iy + 0.5) * h;
      // a silhouette edge crosses the cell: the chord length has a square-root singularity there
      bool edge = false;
      for (const Member* s : column)
        edge = edge || std::abs(std::hypot(x - s->centre[0], y - s->centre[1]) - s->radius) < half_diag;
      if (!edge) {
        add_line(x, y, h, column, chords, m);
        continue;
      }
      for (int a = 0; a < kEdgeSubdivision; ++a)
        for (int b = 0; b < kEdgeSubdivision; ++b)
          add_line(x - h / 2 + (a + 0.5) * hs, y - h / 2 + (b + 0.5) * hs, hs, column, chords, m);
    }
  }
  return m;
}

VolumeMoments union_moments_quadrature(const std::vector<Member>& members, int cells) {
  // Richardson: the grid's error is ~ C h^1.5 (the silhouette's square-root edge)
  const VolumeMoments coarse = union_moments_grid(members, cells), fine = union_moments_grid(members, 2 * cells);
  const double k = std::pow(2.0, 1.5), w = 1 / (k - 1);
  VolumeMoments m;
  m.volume = w * (k * fine.volume - coarse.volume);
  m.first = w * (k * fine.first - coarse.first);
  m.second = w * (k * fine.second - coarse.second);
  return m;
}

VolumeMoments union_moments(const std::vector<Member>& members, int cells) {
  check_members(members);
  const std::vector<Member> kept = drop_contained(members);
  if (kept.size() == 1) return sphere_moments(kept[0]);
  if (kept.size() == 2) return two_sphere_union_moments(kept[0], kept[1]);
  return union_moments_quadrature(kept, cells);
}

Eigen::Matrix3d inertia_per_density(const VolumeMoments& m) {
  const Eigen::Vector3d c = m.first / m.volume;
  const Eigen::Matrix3d sc = m.second - m.volume * c * c.transpose();
  return sc.trace() * Eigen::Matrix3d::Identity() - sc;
}

MassProperties mass_properties(const VolumeMoments& m, double density) {
  MassProperties p;
  p.mass = density * m.volume;
  p.centre = m.first / m.volume;
  p.inertia = density * inertia_per_density(m);
  return p;
}

PrincipalAxes principal_axes(const Eigen::Matrix3d& inertia) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (inertia + inertia.transpose()));
  if (es.info() != Eigen::Success) throw InternalError("principal_axes: eigen decomposition failed");
  PrincipalAxes p;
  p.moments = es.eigenvalues();  // ascending
  p.axes = es.eigenvectors();
  if (p.axes.determinant() < 0) p.axes.col(2) *= -1;  // right-handed body frame
  return p;
}

}  // namespace tx::sim::clump
