// triaxkit's Love-Weber sums on frames exported by YADE 2023.02a, against YADE's own numbers
// (sample_data/decomposition/yade, copied from ../shared/reference/yade; see its README
// sections 5-9). YADE is tension positive; triaxkit reports compression positive.
//
// Which YADE numbers are true Love-Weber stresses (README sections 7 and 9.1):
// - periodic cell: utils.getStress() (cell volume) is the LW stress of the contacts;
// - walls / membrane: getStress() is NOT (wall branch vectors from the Box centre / PFacet
//   reference point, 7-16 % off); sum_bodyStressTensors_times_Vp (the particle-centred sum
//   [sum_ss F (x) (x1 - x2) + sum_ws f (x) (cp - x_s)]) is, and equals triaxkit's
//   sigma_g3 + sigma_g1_rterm + sigma_g2_rterm. README agreement of its own numpy
//   replica: <= 3.5e-15 relative; we allow 1e-14 (other summation order; measured <= 2.4e-15).
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "corrections/decomp_frame.hpp"
#include "corrections/geometry.hpp"
#include "corrections/love_weber.hpp"
#include "test_frames.hpp"
#include "yade_csv.hpp"

namespace tx::corrections {
namespace {

constexpr double kTol = 1e-14;  // relative: max |diff| / max |reference|

std::string dir(const std::string& c) {
  return std::string(TX_SOURCE_DIR) + "/sample_data/decomposition/yade/" + c + "/";
}

Eigen::Matrix3d json_tensor(const std::string& path, const std::string& key) {
  const std::vector<double> v = test::json_numbers(path, key, 9);
  Eigen::Matrix3d t;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) t(i, j) = v[static_cast<std::size_t>(3 * i + j)];
  return t;
}
double json_number(const std::string& path, const std::string& key) { return test::json_numbers(path, key, 1)[0]; }
double relmax(const Eigen::Matrix3d& a, const Eigen::Matrix3d& ref) {
  return (a - ref).cwiseAbs().maxCoeff() / ref.cwiseAbs().maxCoeff();
}

struct YadeFrame {
  Frame frame;
  std::map<std::int64_t, std::int64_t> grain;  // YADE id -> grain index
};

/// Grains (kind 0 with mass > 0: GridConnections are massless Sphere bodies), sphere-sphere
/// contacts as group (3): YADE applies F = fn + fs to id2, so body = id2, other = id1 and
/// branch = x1 - x2 = -b (periodic shift included in b). Resultants = O.forces.f.
YadeFrame load_grains(const std::string& d) {
  YadeFrame y;
  const test::Csv p = test::read_csv_gz(d + "iso_particles.csv.gz");
  std::vector<std::size_t> rows;
  for (std::size_t r = 0; r < p.rows; ++r)
    if (p["kind"][r] == 0 && p["mass"][r] > 0) rows.push_back(r);
  const auto n = static_cast<Eigen::Index>(rows.size());
  Frame& f = y.frame;
  f.grains.position.resize(3, n);
  f.grains.radius.resize(n);
  f.grains.mass.resize(n);
  Matrix3X res(3, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const std::size_t r = rows[static_cast<std::size_t>(k)];
    f.grains.position.col(k) << p["x"][r], p["y"][r], p["z"][r];
    res.col(k) << p["fx"][r], p["fy"][r], p["fz"][r];
    f.grains.radius(k) = p["radius"][r];
    f.grains.mass(k) = p["mass"][r];
    f.grains.id.push_back(static_cast<std::int64_t>(p["id"][r]));
    y.grain[f.grains.id.back()] = k;
  }
  f.grain_resultant = res;
  const test::Csv c = test::read_csv_gz(d + "iso_contacts.csv.gz");
  ForceSet g3;
  for (std::size_t r = 0; r < c.rows; ++r) {
    const Eigen::Vector3d F(c["fnx"][r] + c["fsx"][r], c["fny"][r] + c["fsy"][r], c["fnz"][r] + c["fsz"][r]);
    const Eigen::Vector3d l(-c["bx"][r], -c["by"][r], -c["bz"][r]);
    test::push(g3, F, Eigen::Vector3d(c["cpx"][r], c["cpy"][r], c["cpz"][r]),
               y.grain.at(static_cast<std::int64_t>(c["id2"][r])), y.grain.at(static_cast<std::int64_t>(c["id1"][r])),
               &l);
  }
  f.groups[ForceGroup::grain_grain] = g3;
  return y;
}

/// Sphere-wall contacts: f_on_sphere at cp on the sphere. `group_of(wall_id)` picks the
/// group and platen id (-1: skip); duplicates (isDuplicate == 1, not applied by YADE) only
/// if `with_duplicates`.
template <class GroupOf>
void add_wall_contacts(YadeFrame& y, const std::string& d, GroupOf group_of, bool with_duplicates) {
  const test::Csv w = test::read_csv_gz(d + "iso_wallcontacts.csv.gz");
  for (std::size_t r = 0; r < w.rows; ++r) {
    if (!with_duplicates && w["isDuplicate"][r] == 1) continue;
    const auto [group, other] = group_of(static_cast<std::int64_t>(w["wall_id"][r]));
    test::push(y.frame.groups[group],
               Eigen::Vector3d(w["f_on_sphere_x"][r], w["f_on_sphere_y"][r], w["f_on_sphere_z"][r]),
               Eigen::Vector3d(w["cpx"][r], w["cpy"][r], w["cpz"][r]),
               y.grain.at(static_cast<std::int64_t>(w["sphere_id"][r])), other);
  }
}

FrameGeometry volume_only(double v, double h) {
  FrameGeometry g;
  g.volume = v;
  g.height = h;
  return g;
}

TEST(YadeReference, PeriodicCellInternalStressEqualsGetStress) {
  const std::string d = dir("periodic_linear_N2000");
  const YadeFrame y = load_grains(d);
  const double V = json_number(d + "iso_yade.json", "cell_volume");
  RunMeta meta;
  meta.confining_pressure = 100e3;
  const FrameDecomposition dec = decompose_frame(y.frame, meta, volume_only(V, 0.07));
  const Eigen::Matrix3d ours = dec.internal.at(ForceGroup::grain_grain);
  const Eigen::Matrix3d yade = -json_tensor(d + "iso_yade.json", "getStress_default");
  const double err = relmax(ours, yade);
  RecordProperty("rel_error", test::sci(err));
  EXPECT_LT(err, kTol) << ours << "\nvs\n" << yade;
  EXPECT_NEAR(ours(0, 0), 100000.10204178678, 1e-6);  // YADE: -100000.10 Pa tension positive
  // No external groups in a periodic cell: Eq. 4 is absent, not zero.
  EXPECT_FALSE(dec.eq4.left);
  EXPECT_TRUE(std::isnan(dec.eq4.residual_norm));
}

TEST(YadeReference, WallsParticleCentredStressAndBoundaryFormClosure) {
  const std::string d = dir("walls_linear_N3000");
  YadeFrame y = load_grains(d);
  // Axial direction of this case is y (walls 2, 3): those are the "platens" (group 1).
  add_wall_contacts(
      y, d,
      [](std::int64_t id) {
        return id == 2 || id == 3 ? std::pair{ForceGroup::platen_grain, id - 2}
                                  : std::pair{ForceGroup::membrane_grain, id};
      },
      false);
  const std::string js = d + "iso_yade.json";
  const double V = json_number(js, "volume_used");
  y.frame.scalars["sample_volume"] = V;
  y.frame.scalars["sample_height"] = json_number(js, "tsc.height");  // no platen state in this frame
  RunMeta meta;
  meta.confining_pressure = 100e3;
  const FrameGeometry geo = frame_geometry(y.frame, meta, GeometryOptions{}, "walls");
  ASSERT_EQ(geo.volume_method, "frame_scalar");
  const FrameDecomposition dec = decompose_frame(y.frame, meta, geo);
  const Eigen::Matrix3d true_lw = dec.internal.at(ForceGroup::grain_grain) +
                                  dec.boundary_r_term.at(ForceGroup::platen_grain) +
                                  dec.boundary_r_term.at(ForceGroup::membrane_grain);
  const Eigen::Matrix3d yade_lw = -json_tensor(js, "sum_bodyStressTensors_times_Vp") / V;
  const double err = relmax(true_lw, yade_lw);
  RecordProperty("rel_error_lw", test::sci(err));
  EXPECT_LT(err, kTol) << true_lw << "\nvs\n" << yade_lw;
  // Boundary form = internal form once the resultant term is in (Eq. 4).
  ASSERT_TRUE(dec.eq4.residual);
  const double closure = dec.eq4.residual_norm / dec.eq4.left->cwiseAbs().maxCoeff();
  RecordProperty("rel_eq4_residual", test::sci(closure));
  EXPECT_LT(closure, kTol);
  // ... and without the resultant term it does not close (the frame is not static).
  EXPECT_GT(relmax(dec.internal.at(ForceGroup::grain_grain), *dec.eq4.left), 1e-5);
  // Pitfall 9.1: YADE's getStress(V) is ~12.5 % too compressive with walls.
  const Eigen::Matrix3d get_stress = -json_tensor(js, "getStress_volume");
  const double off = (get_stress(0, 0) - true_lw(0, 0)) / true_lw(0, 0);
  EXPECT_GT(off, 0.12);
  EXPECT_LT(off, 0.135);
  // The walls are at ~100 kPa (TSC); the true LW stress too, to the r-term / contact-point
  // offset (README 7: 3.6e-4 at iso).
  EXPECT_NEAR(true_lw(1, 1), 100e3, 0.001 * 100e3);
}

YadeFrame membrane_frame(bool with_duplicates, const std::string& d) {
  YadeFrame y = load_grains(d);
  add_wall_contacts(
      y, d,
      [](std::int64_t id) {
        return id <= 1 ? std::pair{ForceGroup::platen_grain, id} : std::pair{ForceGroup::membrane_grain, id};
      },
      with_duplicates);
  return y;
}

TEST(YadeReference, MembraneParticleCentredStressAndClosure) {
  const std::string d = dir("membrane_linear_N1000");
  const std::string js = d + "iso_yade.json";
  const double V = json_number(js, "volume_used");
  RunMeta meta;
  meta.confining_pressure = 100e3;
  // YADE's bodyStressTensors include the stale duplicate PFacet contacts (README 9.3).
  {
    const YadeFrame y = membrane_frame(true, d);
    const FrameDecomposition dec = decompose_frame(y.frame, meta, volume_only(V, 0.08));
    const Eigen::Matrix3d true_lw = dec.internal.at(ForceGroup::grain_grain) +
                                    dec.boundary_r_term.at(ForceGroup::platen_grain) +
                                    dec.boundary_r_term.at(ForceGroup::membrane_grain);
    const Eigen::Matrix3d yade_lw = -json_tensor(js, "sum_bodyStressTensors_times_Vp") / V;
    const double err = relmax(true_lw, yade_lw);
    RecordProperty("rel_error_lw", test::sci(err));
    EXPECT_LT(err, kTol) << true_lw << "\nvs\n" << yade_lw;
  }
  // The physical frame (duplicates left out) closes Eq. 4.
  const YadeFrame y = membrane_frame(false, d);
  const FrameDecomposition dec = decompose_frame(y.frame, meta, volume_only(V, 0.08));
  const double closure = dec.eq4.residual_norm / dec.eq4.left->cwiseAbs().maxCoeff();
  RecordProperty("rel_eq4_residual", test::sci(closure));
  EXPECT_LT(closure, kTol);
  // README 7: particle-centred LW sigma_rr = -94.0 kPa, sigma_zz = -89.4 kPa at iso.
  const Eigen::Matrix3d s = dec.internal.at(ForceGroup::grain_grain) +
                            dec.boundary_r_term.at(ForceGroup::platen_grain) +
                            dec.boundary_r_term.at(ForceGroup::membrane_grain);
  EXPECT_NEAR(0.5 * (s(0, 0) + s(1, 1)), 94.0e3, 0.5e3);
  EXPECT_NEAR(s(2, 2), 89.4e3, 0.1e3);
}

/// Membrane of the YADE membrane case as triaxkit groups: nodes (GridNodes) with the PFacets
/// as facets; (5) = the script's pressure forces at the nodes; (6) = links (force on id2,
/// branch x1 - x2); (4) = O-ring forces on the clamped end rings (dynamic = 0): the platens
/// hold them, so F4 = -O.forces.f; R_m = O.forces.f of the free nodes, 0 on clamped ones.
/// Group (2) contact points are moved onto the PFacet's node plane when `project_points`
/// (YADE hands the reaction to the three nodes there).
YadeFrame membrane_system(const std::string& d, bool project_points) {
  YadeFrame y = membrane_frame(false, d);
  Frame& f = y.frame;
  const test::Csv nodes = test::read_csv_gz(d + "iso_membrane_nodes.csv.gz");
  const test::Csv pf = test::read_csv_gz(d + "iso_membrane_pfacets.csv.gz");
  const test::Csv links = test::read_csv_gz(d + "iso_membrane_links.csv.gz");
  MembraneState m;
  std::map<std::int64_t, std::int64_t> node;
  const auto nn = static_cast<Eigen::Index>(nodes.rows);
  m.node_position.resize(3, nn);
  Matrix3X rm = Matrix3X::Zero(3, nn);
  ForceSet g4, g5, g6;
  for (std::size_t r = 0; r < nodes.rows; ++r) {
    const auto k = static_cast<Eigen::Index>(r);
    m.node_position.col(k) << nodes["x"][r], nodes["y"][r], nodes["z"][r];
    node[static_cast<std::int64_t>(nodes["id"][r])] = k;
    m.node_ring.push_back(nodes["ring"][r] == 0 ? 0 : (nodes["ring"][r] == 12 ? 1 : -1));
    const Eigen::Vector3d total(nodes["fx_total"][r], nodes["fy_total"][r], nodes["fz_total"][r]);
    test::push(g5, Eigen::Vector3d(nodes["fx_pressure"][r], nodes["fy_pressure"][r], nodes["fz_pressure"][r]),
               m.node_position.col(k), k, -1);
    if (nodes["dynamic"][r] == 0)
      test::push(g4, -total, m.node_position.col(k), k, nodes["ring"][r] == 0 ? 0 : 1);
    else
      rm.col(k) = total;
  }
  std::map<std::int64_t, Eigen::Vector3<std::int64_t>> facet_nodes;
  m.facets.resize(3, static_cast<Eigen::Index>(pf.rows));
  for (std::size_t r = 0; r < pf.rows; ++r) {
    const Eigen::Vector3<std::int64_t> t(node.at(static_cast<std::int64_t>(pf["node1"][r])),
                                         node.at(static_cast<std::int64_t>(pf["node2"][r])),
                                         node.at(static_cast<std::int64_t>(pf["node3"][r])));
    m.facets.col(static_cast<Eigen::Index>(r)) = t;
    facet_nodes[static_cast<std::int64_t>(pf["pfacet_id"][r])] = t;
  }
  for (std::size_t r = 0; r < links.rows; ++r) {
    const std::int64_t a = node.at(static_cast<std::int64_t>(links["id1"][r])),
                       b = node.at(static_cast<std::int64_t>(links["id2"][r]));
    const Eigen::Vector3d F(links["fnx"][r] + links["fsx"][r], links["fny"][r] + links["fsy"][r],
                            links["fnz"][r] + links["fsz"][r]);
    const Eigen::Vector3d l = m.node_position.col(a) - m.node_position.col(b);
    test::push(g6, F, 0.5 * (m.node_position.col(a) + m.node_position.col(b)), b, a, &l);
  }
  if (project_points) {
    ForceSet& g2 = f.groups.at(ForceGroup::membrane_grain);
    for (std::size_t k = 0; k < g2.size(); ++k) {
      const auto& t = facet_nodes.at(g2.other[k]);
      const Eigen::Vector3d a = m.node_position.col(t(0)), b = m.node_position.col(t(1)), c = m.node_position.col(t(2));
      const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
      const auto col = static_cast<Eigen::Index>(k);
      const Eigen::Vector3d x = g2.point.col(col);
      g2.point.col(col) = x - n.dot(x - a) * n;
    }
  }
  f.groups[ForceGroup::oring] = g4;
  f.groups[ForceGroup::fluid_membrane] = g5;
  f.groups[ForceGroup::membrane_internal] = g6;
  f.membrane = m;
  f.membrane_resultant = rm;
  return y;
}

TEST(YadeReference, MembraneEqs5And6Closure) {
  // Measured: with the group (2) points on the PFacet node planes, Eq. 5 / Eq. 6 close to
  // 11.9 Pa (1.2e-4 p) against terms of ~20 kPa; with YADE's contact points (mid-overlap,
  // ~rn off the node plane) they miss by 11.2 kPa: the transfer term must use the point
  // where the membrane receives the reaction. Not round-off: YADE's split of a PFacet
  // contact onto its nodes is not exactly barycentric at the projected point (near edges).
  const std::string d = dir("membrane_linear_N1000");
  RunMeta meta;
  meta.confining_pressure = 100e3;
  double res6[2] = {0, 0};
  DecompositionOptions as_given;
  as_given.transfer_reference = TransferReference::contact_point;
  for (bool project : {false, true}) {
    const YadeFrame y = membrane_system(d, project);
    const FrameGeometry geo = frame_geometry(y.frame, meta, GeometryOptions{}, "yade membrane");
    // This frame names PFacets by their YADE body id (not the facet index the automatic
    // facet-plane transfer point needs, issue 15): the points are taken as given (projected
    // here by hand); the reader's frames go the automatic way (CliReanalysis tests).
    const FrameDecomposition dec = decompose_frame(y.frame, meta, geo, as_given);
    ASSERT_TRUE(dec.eq5.residual && dec.eq6.residual);
    EXPECT_LT(dec.eq4.residual_norm / 100e3, 1e-13);
    EXPECT_NEAR(dec.eq5.residual_norm, dec.eq6.residual_norm, 1e-9 * dec.eq6.residual_norm);
    res6[project] = dec.eq6.residual_fraction;
    // Applied lateral pressure: radial = p, axial = the closed form (YADE applies -pA/3 per node).
    const Eigen::Matrix3d s5 = dec.boundary.at(ForceGroup::fluid_membrane);
    EXPECT_NEAR(dec.applied_rad_over_p, 1.0, 1e-12);
    EXPECT_NEAR(s5(2, 2), dec.applied_zz_closed_form, 1e-10 * 100e3);
    EXPECT_LT(s5(2, 2), 0.0);  // iso frame: shorter than the prism of the end rows (hex mesh)
    // The membrane takes ~20 kPa radially (applied minus transmitted at grain centres).
    EXPECT_GT(0.5 * ((*dec.membrane_stress)(0, 0) + (*dec.membrane_stress)(1, 1)), 15e3);
  }
  RecordProperty("eq6_res_frac_contact_points", test::sci(res6[0]));
  RecordProperty("eq6_res_frac_projected", test::sci(res6[1]));
  EXPECT_GT(res6[0], 0.05);
  EXPECT_LT(res6[1], 2e-4);
}

TEST(YadeReference, MembraneMeshGeometryMatchesYade) {
  const std::string d = dir("membrane_linear_N1000");
  const std::string js = d + "iso_yade.json";
  const test::Csv nodes = test::read_csv_gz(d + "iso_membrane_nodes.csv.gz");
  const test::Csv pf = test::read_csv_gz(d + "iso_membrane_pfacets.csv.gz");
  MembraneState m;
  std::map<std::int64_t, std::int64_t> node;
  m.node_position.resize(3, static_cast<Eigen::Index>(nodes.rows));
  for (std::size_t r = 0; r < nodes.rows; ++r) {
    m.node_position.col(static_cast<Eigen::Index>(r)) << nodes["x"][r], nodes["y"][r], nodes["z"][r];
    node[static_cast<std::int64_t>(nodes["id"][r])] = static_cast<std::int64_t>(r);
    m.node_ring.push_back(nodes["ring"][r] == 0 ? 0 : (nodes["ring"][r] == 12 ? 1 : -1));
  }
  m.facets.resize(3, static_cast<Eigen::Index>(pf.rows));
  for (std::size_t r = 0; r < pf.rows; ++r)
    m.facets.col(static_cast<Eigen::Index>(r)) << node.at(static_cast<std::int64_t>(pf["node1"][r])),
        node.at(static_cast<std::int64_t>(pf["node2"][r])), node.at(static_cast<std::int64_t>(pf["node3"][r]));
  Frame f;
  f.membrane = m;
  const FrameGeometry g = frame_geometry(f, RunMeta{}, GeometryOptions{}, "yade membrane");
  EXPECT_EQ(g.volume_method, "membrane_facets");
  EXPECT_NEAR(g.volume, json_number(js, "volume_mesh_node_centres"), 1e-12 * g.volume);
  EXPECT_NEAR(g.lateral_area, json_number(js, "lateral_area_mesh"), 1e-12 * g.lateral_area);
  EXPECT_NEAR(g.a_end_bottom, json_number(js, "cap_area_bot"), 1e-12 * g.a_end);
  EXPECT_NEAR(g.a_end_top, json_number(js, "cap_area_top"), 1e-12 * g.a_end);
  EXPECT_NEAR(g.height, json_number(js, "sample_height"), 1e-12);
}

}  // namespace
}  // namespace tx::corrections
