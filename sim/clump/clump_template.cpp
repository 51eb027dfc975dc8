#include "sim/clump/clump_template.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/error.hpp"

namespace tx::sim::clump {

double ClumpTemplate::min_radius() const {
  double r = INFINITY;
  for (const Member& m : members) r = std::min(r, m.radius);
  return r;
}

double ClumpTemplate::equivalent_diameter() const { return std::cbrt(6 * volume / M_PI); }

ClumpTemplate ClumpTemplate::scaled(double factor) const {
  if (!(factor > 0) || !std::isfinite(factor))
    throw InputError("",
                     "clump template '" + name + "': scale factor must be > 0 (got " + std::to_string(factor) + ")");
  ClumpTemplate t = *this;
  for (Member& m : t.members) {
    m.centre *= factor;
    m.radius *= factor;
  }
  t.volume *= factor * factor * factor;
  t.inertia *= std::pow(factor, 5);
  return t;
}

ClumpTemplate make_template(std::string name, const std::vector<Member>& members, int cells, TemplateFrame* frame) {
  const VolumeMoments vm = union_moments(members, cells);
  const Eigen::Vector3d c = vm.first / vm.volume;
  const PrincipalAxes pa = principal_axes(inertia_per_density(vm));
  ClumpTemplate t;
  t.name = std::move(name);
  t.volume = vm.volume;
  t.inertia = pa.moments;
  for (const Member& m : drop_contained(members)) t.members.push_back({pa.axes.transpose() * (m.centre - c), m.radius});
  if (frame) *frame = {c, pa.axes};
  return t;
}

}  // namespace tx::sim::clump
