#include "sim/clump/shape_generator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "sim/clump/polyhedron_hull.hpp"

namespace tx::sim::clump {

namespace {

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny portable generator, so templates are the same
/// everywhere (std distributions are not specified bit for bit).
struct SplitMix64 {
  std::uint64_t s;
  double uniform() {  // [0, 1)
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  }
};

void check_recipe(const ShapeRecipe& r) {
  const auto bad = [](const std::string& field, const std::string& what) {
    throw InputError("", "shape recipe: " + field + " " + what);
  };
  if (!(r.elongation >= 1)) bad("elongation", "must be >= 1 (L/I)");
  if (!(r.flakiness >= 1)) bad("flakiness", "must be >= 1 (I/S)");
  if (r.hull_points < 4) bad("hull_points", "must be >= 4");
  if (!(r.min_radius_ratio > 0 && r.min_radius_ratio <= 1)) bad("min_radius_ratio", "must be in (0, 1]");
  if (r.max_members < 1) bad("max_members", "must be >= 1");
  if (r.grid < 8) bad("grid", "must be >= 8");
}

/// Step 3 of the recipe: greedy largest inscribed spheres on a grid.
std::vector<Member> fill(const ConvexPolyhedron& hull, const ShapeRecipe& r) {
  Eigen::Vector3d lo = hull.vertices[0], hi = lo;
  for (const Eigen::Vector3d& v : hull.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double h = (hi - lo).maxCoeff() / r.grid;
  std::vector<std::pair<double, Eigen::Vector3d>> cand;
  for (double x = lo[0] + h / 2; x < hi[0]; x += h)
    for (double y = lo[1] + h / 2; y < hi[1]; y += h)
      for (double z = lo[2] + h / 2; z < hi[2]; z += h) {
        const Eigen::Vector3d p(x, y, z);
        const double d = hull.inner_distance(p);
        if (d > 0) cand.emplace_back(d, p);
      }
  std::stable_sort(cand.begin(), cand.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<Member> members;
  for (const auto& [radius, p] : cand) {
    if (static_cast<int>(members.size()) >= r.max_members || radius < r.min_radius_ratio * cand[0].first) break;
    bool covered = false;
    for (const Member& m : members) covered = covered || (p - m.centre).squaredNorm() < m.radius * m.radius;
    if (!covered) members.push_back({p, radius});
  }
  return members;
}

/// Quadrature cells of the templates (twice the default: ballast clumps have many silhouette arcs).
constexpr int kTemplateCells = 512;

double relative_change(const VolumeMoments& a, const VolumeMoments& b) {
  const Eigen::Matrix3d ja = inertia_per_density(a), jb = inertia_per_density(b);
  return std::max(std::abs(a.volume - b.volume) / b.volume, (ja - jb).norm() / jb.norm());
}

}  // namespace

std::pair<double, double> extent_ratios(const ClumpTemplate& t) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const Member& m : t.members) {
    lo = lo.cwiseMin((m.centre.array() - m.radius).matrix());
    hi = hi.cwiseMax((m.centre.array() + m.radius).matrix());
  }
  std::array<double, 3> e{hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
  std::sort(e.begin(), e.end(), std::greater<>());
  return {e[0] / e[1], e[1] / e[2]};
}

GeneratedShape generate_shape(const std::string& name, const ShapeRecipe& recipe) {
  check_recipe(recipe);
  SplitMix64 rng{recipe.seed};
  const Eigen::Vector3d axes(1, 1 / recipe.elongation, 1 / (recipe.elongation * recipe.flakiness));
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < recipe.hull_points; ++i) {
    const double z = 2 * rng.uniform() - 1, phi = 2 * M_PI * rng.uniform(), s = std::sqrt(1 - z * z);
    pts.push_back(axes.cwiseProduct(Eigen::Vector3d(s * std::cos(phi), s * std::sin(phi), z)));
  }
  const ConvexPolyhedron hull = convex_hull(pts);
  const std::vector<Member> members = fill(hull, recipe);
  GeneratedShape g;
  g.recipe = recipe;
  const ClumpTemplate raw = make_template(name, members, kTemplateCells);
  const double scale = 1 / raw.equivalent_diameter();
  g.shape = raw.scaled(scale);
  const auto [el, fl] = extent_ratios(g.shape);
  g.stats.elongation = el;
  g.stats.flakiness = fl;
  g.stats.convexity = raw.volume / hull.volume;
  g.stats.hull_sphericity = std::cbrt(M_PI) * std::pow(6 * hull.volume, 2.0 / 3.0) / hull.area;
  g.stats.members = static_cast<int>(g.shape.members.size());
  g.stats.quadrature_error = g.stats.members > 2 ? relative_change(union_moments(members, kTemplateCells),
                                                                   union_moments(members, 2 * kTemplateCells))
                                                 : 0.0;
  return g;
}

}  // namespace tx::sim::clump
