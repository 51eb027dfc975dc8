#pragma once
// Builds frames with every field of the data model filled with random values (tests only).
#include <random>

#include "core/run.hpp"

namespace tx::testing {

inline Frame random_full_frame(std::mt19937& rng, int n_grains, int n_nodes, int k) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto m3 = [&](int n) {
    Matrix3X m(3, n);
    for (int i = 0; i < m.size(); ++i) m.data()[i] = u(rng) * 1e-3;
    return m;
  };
  auto pos = [&](int n) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = 1e-4 + std::abs(u(rng)) * 1e-3;
    return v;
  };
  Frame f;
  f.step = 1000 * k + 7;
  f.time = 1e-3 * k + 1e-9;
  f.stage = k == 0 ? Stage::consolidation : Stage::shear;
  f.grains.position = m3(n_grains);
  f.grains.velocity = m3(n_grains);
  f.grains.angular_velocity = m3(n_grains);
  f.grains.radius = pos(n_grains);
  f.grains.mass = pos(n_grains);
  for (int i = 0; i < n_grains; ++i) f.grains.id.push_back(10 + 3 * i);
  f.grain_resultant = m3(n_grains);
  std::uniform_int_distribution<int> gi(0, n_grains - 1), ni(0, n_nodes - 1);
  for (ForceGroup g : kAllGroups) {
    const bool pair = g == ForceGroup::grain_grain || g == ForceGroup::membrane_internal;
    const int c = 5 + static_cast<int>(g);
    ForceSet fs;
    fs.resize(static_cast<std::size_t>(c), pair);
    fs.force = m3(c);
    fs.point = m3(c);
    if (pair) fs.branch = m3(c);
    for (int i = 0; i < c; ++i) {
      const bool on_grain = static_cast<int>(g) <= 3;
      fs.body[static_cast<std::size_t>(i)] = on_grain ? gi(rng) : ni(rng);
      fs.other[static_cast<std::size_t>(i)] = g == ForceGroup::grain_grain ? gi(rng) : -1;
    }
    f.groups.emplace(g, std::move(fs));
  }
  MembraneState ms;
  ms.kind = MembraneKind::faceted;
  ms.node_position = m3(n_nodes);
  ms.node_velocity = m3(n_nodes);
  ms.node_mass = pos(n_nodes);
  for (int i = 0; i < n_nodes; ++i) ms.node_ring.push_back(static_cast<std::int8_t>(i % 3 - 1));
  ms.facets.resize(3, n_nodes);
  for (int i = 0; i < n_nodes; ++i) ms.facets.col(i) << i, (i + 1) % n_nodes, (i + 2) % n_nodes;
  f.membrane = ms;
  f.membrane_resultant = m3(n_nodes);
  PlatenState p;
  p.bottom_z = u(rng);
  p.top_z = 1 + u(rng);
  p.bottom_velocity = u(rng);
  p.top_velocity = u(rng);
  p.bottom_force = Eigen::Vector3d(u(rng), u(rng), u(rng));
  p.top_force = Eigen::Vector3d(u(rng), u(rng), u(rng));
  f.platens = p;
  f.energy = EnergyBudget{u(rng), u(rng), u(rng), u(rng)};
  f.scalars["inertial_number"] = u(rng);
  f.scalars["dt"] = 1e-7;
  f.restart["springs"] = Eigen::MatrixXd::Random(5, 4);
  return f;
}

inline RunMeta full_meta() {
  RunMeta m;
  m.name = "roundtrip";
  m.producer = "triaxkit-test";
  m.producer_version = "0.1";
  m.scene_text = "[sample]\nheight = \"76 mm\"\n";
  m.lateral_boundary = "faceted_membrane";
  m.initial_height = 0.076;
  m.initial_diameter = 0.038;
  m.confining_pressure = 60e3;
  m.timestep = 1.5e-7;
  m.membrane = MembraneParams{"faceted", 1.4e6, 0.3, 0.3e-3};
  m.gravity = Eigen::Vector3d(0, 0, -9.81);
  m.provenance["source"] = "unit test";
  return m;
}

}  // namespace tx::testing
