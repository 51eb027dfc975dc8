#include "core/run.hpp"

#include <cmath>

#include "core/error.hpp"

namespace tx {

std::string_view group_name(ForceGroup g) {
  switch (g) {
    case ForceGroup::platen_grain: return "platen_grain";
    case ForceGroup::membrane_grain: return "membrane_grain";
    case ForceGroup::grain_grain: return "grain_grain";
    case ForceGroup::oring: return "oring";
    case ForceGroup::fluid_membrane: return "fluid_membrane";
    case ForceGroup::membrane_internal: return "membrane_internal";
  }
  return "?";
}

ForceGroup group_from_name(std::string_view name) {
  for (ForceGroup g : kAllGroups)
    if (group_name(g) == name) return g;
  throw InputError(
      "", "unknown force group '" + std::string(name) +
              "' (known: platen_grain, membrane_grain, grain_grain, oring, fluid_membrane, membrane_internal)");
}

std::string_view membrane_kind_name(MembraneKind k) { return k == MembraneKind::faceted ? "faceted" : "bonded"; }

std::string_view stage_name(Stage s) {
  switch (s) {
    case Stage::unknown: return "unknown";
    case Stage::generation: return "generation";
    case Stage::consolidation: return "consolidation";
    case Stage::shear: return "shear";
  }
  return "?";
}

void ForceSet::resize(std::size_t n, bool with_branch) {
  const auto c = static_cast<Eigen::Index>(n);
  force.resize(3, c);
  point.resize(3, c);
  branch.resize(3, with_branch ? c : 0);
  body.resize(n);
  other.resize(n);
}

namespace {

template <class M>
void require_finite(const M& m, const std::string& loc, const std::string& field) {
  for (Eigen::Index k = 0; k < m.size(); ++k)
    if (!std::isfinite(m.data()[k]))
      throw InputError(loc, field + ": value " + std::to_string(m.data()[k]) + " at element " + std::to_string(k) +
                                " is not finite");
}

void require_cols(Eigen::Index got, Eigen::Index want, const std::string& loc, const std::string& field,
                  bool optional = false) {
  if (optional && got == 0) return;
  if (got != want)
    throw InputError(loc, field + ": expected " + std::to_string(want) + " entries, got " + std::to_string(got));
}

void require_index(const IndexVector& v, std::int64_t lo, std::int64_t n, const std::string& loc,
                   const std::string& field) {
  for (std::size_t k = 0; k < v.size(); ++k)
    if (v[k] < lo || v[k] >= n)
      throw InputError(loc, field + ": index " + std::to_string(v[k]) + " at row " + std::to_string(k) +
                                " is out of range [" + std::to_string(lo) + ", " + std::to_string(n) + ")");
}

}  // namespace

void validate_frame(const Frame& f, const std::string& loc) {
  const auto n = static_cast<Eigen::Index>(f.grains.size());
  const GrainState& g = f.grains;
  require_cols(g.velocity.cols(), n, loc, "grains/velocity", true);
  require_cols(g.angular_velocity.cols(), n, loc, "grains/angular_velocity", true);
  require_cols(g.radius.size(), n, loc, "grains/radius");
  require_cols(g.mass.size(), n, loc, "grains/mass", true);
  require_cols(static_cast<Eigen::Index>(g.id.size()), n, loc, "grains/id", true);
  require_finite(g.position, loc, "grains/position");
  require_finite(g.velocity, loc, "grains/velocity");
  require_finite(g.angular_velocity, loc, "grains/angular_velocity");
  require_finite(g.radius, loc, "grains/radius");
  require_finite(g.mass, loc, "grains/mass");
  for (Eigen::Index k = 0; k < g.radius.size(); ++k)
    if (!(g.radius[k] > 0))
      throw InputError(loc, "grains/radius: radius " + std::to_string(g.radius[k]) + " of grain " + std::to_string(k) +
                                " must be > 0");
  for (Eigen::Index k = 0; k < g.mass.size(); ++k)
    if (!(g.mass[k] > 0))
      throw InputError(
          loc, "grains/mass: mass " + std::to_string(g.mass[k]) + " of grain " + std::to_string(k) + " must be > 0");
  if (f.platens) {
    const PlatenState& p = *f.platens;
    const Eigen::Vector2d z(p.bottom_z, p.top_z), v(p.bottom_velocity, p.top_velocity);
    Eigen::Matrix<double, 3, 2> force;
    force << p.bottom_force, p.top_force;
    require_finite(z, loc, "platens/z");
    require_finite(v, loc, "platens/velocity");
    require_finite(force, loc, "platens/force");
  }
  if (f.grain_resultant) {
    require_cols(f.grain_resultant->cols(), n, loc, "grain_resultant");
    require_finite(*f.grain_resultant, loc, "grain_resultant");
  }
  Eigen::Index m = 0;
  if (f.membrane) {
    const MembraneState& ms = *f.membrane;
    m = static_cast<Eigen::Index>(ms.node_count());
    require_finite(ms.node_position, loc, "membrane/node_position");
    require_cols(ms.node_velocity.cols(), m, loc, "membrane/node_velocity", true);
    require_finite(ms.node_velocity, loc, "membrane/node_velocity");
    require_cols(ms.node_mass.size(), m, loc, "membrane/node_mass", true);
    require_finite(ms.node_mass, loc, "membrane/node_mass");
    require_cols(ms.node_radius.size(), m, loc, "membrane/node_radius", true);
    require_finite(ms.node_radius, loc, "membrane/node_radius");
    require_cols(static_cast<Eigen::Index>(ms.node_ring.size()), m, loc, "membrane/node_ring", true);
    for (std::size_t k = 0; k < ms.node_ring.size(); ++k)
      if (ms.node_ring[k] < -1 || ms.node_ring[k] > 1)
        throw InputError(loc, "membrane/node_ring: value " + std::to_string(ms.node_ring[k]) + " at row " +
                                  std::to_string(k) + " must be -1, 0 or 1");
    for (Eigen::Index k = 0; k < ms.facets.size(); ++k)
      if (ms.facets.data()[k] < 0 || ms.facets.data()[k] >= m)
        throw InputError(loc, "membrane/facets: node index " + std::to_string(ms.facets.data()[k]) +
                                  " out of range [0, " + std::to_string(m) + ")");
    for (Eigen::Index k = 0; k < ms.bonds.size(); ++k)
      if (ms.bonds.data()[k] < 0 || ms.bonds.data()[k] >= m)
        throw InputError(loc, "membrane/bonds: node index " + std::to_string(ms.bonds.data()[k]) +
                                  " out of range [0, " + std::to_string(m) + ")");
    if (f.membrane_resultant) {
      require_cols(f.membrane_resultant->cols(), m, loc, "membrane_resultant");
      require_finite(*f.membrane_resultant, loc, "membrane_resultant");
    }
  } else if (f.membrane_resultant) {
    throw InputError(loc, "membrane_resultant: present without a membrane");
  }
  for (const auto& [grp, fs] : f.groups) {
    const std::string base = "groups/" + std::string(group_name(grp));
    const auto c = static_cast<Eigen::Index>(fs.size());
    require_cols(fs.point.cols(), c, loc, base + "/point");
    require_cols(fs.branch.cols(), c, loc, base + "/branch", true);
    require_cols(static_cast<Eigen::Index>(fs.body.size()), c, loc, base + "/body");
    require_cols(static_cast<Eigen::Index>(fs.other.size()), c, loc, base + "/other");
    require_finite(fs.force, loc, base + "/force");
    require_finite(fs.point, loc, base + "/point");
    require_finite(fs.branch, loc, base + "/branch");
    const bool on_grain =
        grp == ForceGroup::platen_grain || grp == ForceGroup::membrane_grain || grp == ForceGroup::grain_grain;
    if (on_grain) require_index(fs.body, 0, n, loc, base + "/body");
    if (grp == ForceGroup::grain_grain) require_index(fs.other, 0, n, loc, base + "/other");
    if ((grp == ForceGroup::oring) && f.membrane) require_index(fs.body, 0, m, loc, base + "/body");
  }
}

}  // namespace tx
