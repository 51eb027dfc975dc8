// Golden forces of every contact law, LAMMPS-style (unittest/force-styles): each law has a data
// file tests/sim/contact_laws/<key>.golden with its parameters and a path of contact states
// (a static load, an approach, tangential loading, sliding and unloading), and the forces the
// kernel must give, checked to 1e-12. The file also states a closed-form static force (for
// Hertz-Mindlin the two-sphere 1.00214 N that LAMMPS and LIGGGHTS print) and every row is
// checked against Coulomb's cap. After a deliberate change of a law, print the new values
// with TX_GOLDEN_PRINT=1 and review them before replacing the rows.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "sim/contact/registry.hpp"

namespace {
namespace fs = std::filesystem;
using namespace tx::sim;

const fs::path kDir = fs::path(TX_SOURCE_DIR) / "tests/sim/contact_laws";

struct Row {
  double in[7];   // overlap, n (3), v (3)
  double out[8];  // F_n, F_ne, S_n, F_t (3), dissipated, spring energy after the step
  bool has_out = false;
};

struct Golden {
  std::map<std::string, std::string> keys;
  std::vector<Row> rows;
  double number(const std::string& k) const { return std::stod(keys.at(k)); }
};

Golden read_golden(const fs::path& p) {
  std::ifstream in(p);
  Golden g;
  std::string line;
  while (std::getline(in, line)) {
    if (const std::size_t c = line.find('#'); c != std::string::npos) line.resize(c);
    std::istringstream s(line);
    std::string first;
    if (!(s >> first)) continue;
    if (first == "row") {
      Row r;
      for (double& x : r.in) s >> x;
      std::string arrow;
      if (s >> arrow && arrow == "->") {
        for (double& x : r.out) s >> x;
        r.has_out = !s.fail();
      }
      g.rows.push_back(r);
    } else {
      std::string eq, value;
      s >> eq >> value;
      g.keys[first] = value;
    }
  }
  return g;
}

/// The grains' and the other side's tables from the file (grain.<key>, other.<key>).
ContactMaterial material(const Golden& g, const std::string& side) {
  ContactMaterial m;
  m.table = "materials." + side;
  m.youngs_modulus = g.number(side + ".youngs_modulus");
  m.poisson_ratio = g.number(side + ".poisson_ratio");
  m.friction = g.keys.count(side + ".friction") ? g.number(side + ".friction") : 0;
  m.restitution = g.keys.count(side + ".restitution") ? g.number(side + ".restitution") : 1;
  contact::for_each_law([&](auto t) {
    for (const LawKey& k : decltype(t)::type::keys)
      m.values[std::string(k.leaf)] = g.keys.count(side + "." + std::string(k.leaf))
                                          ? g.number(side + "." + std::string(k.leaf))
                                          : std::stod(std::string(k.def));
  });
  return m;
}

std::vector<std::string> golden_files() {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(kDir))
    if (e.path().extension() == ".golden") out.push_back(e.path().stem().string());
  std::sort(out.begin(), out.end());
  return out;
}

class ContactLawGolden : public ::testing::TestWithParam<std::string> {};

TEST_P(ContactLawGolden, KernelGivesItsGoldenForces) {
  const Golden g = read_golden(kDir / (GetParam() + ".golden"));
  ASSERT_EQ(g.keys.at("law"), GetParam()) << "a file is named after its law";
  const contact::ContactLaw law = contact::make_contact_law(GetParam(), material(g, "grain"), material(g, "other"));
  const double r_star = g.number("r_star"), m_star = g.number("m_star"), dt = g.number("dt");
  const bool print = std::getenv("TX_GOLDEN_PRINT") != nullptr;
  std::visit(
      [&](const auto& l) {
        using Law = std::decay_t<decltype(l)>;
        const contact::PairConstants pc = l.pair_constants(r_star, m_star);
        double h[Law::history_size] = {};
        ASSERT_GE(g.rows.size(), 10u);
        for (std::size_t k = 0; k < g.rows.size(); ++k) {
          const Row& r = g.rows[k];
          const contact::ContactGeometry geo{{r.in[1], r.in[2], r.in[3]}, r.in[0], {r.in[4], r.in[5], r.in[6]}};
          double diss = 0;
          const contact::ContactForce f = l.force(geo, pc, h, dt, diss);
          double spring = 0;
          l.add_stored_energy(r_star, r.in[0], h, spring);
          const double got[8] = {f.normal, f.elastic, f.stiffness, f.t[0], f.t[1], f.t[2], diss, spring};
          if (print) {
            std::printf("row");
            for (double x : r.in) std::printf(" %.17g", x);
            std::printf(" ->");
            for (double x : got) std::printf(" %.17g", x);
            std::printf("\n");
            continue;
          }
          ASSERT_TRUE(r.has_out) << "row " << k + 1 << " has no golden values (print them with TX_GOLDEN_PRINT=1)";
          // every value to 1e-12 of itself (a component that is zero up to round-off: 1e-15 of
          // the row's largest force; energies: 1e-24 J)
          const double fscale =
              std::max({std::abs(r.out[0]), std::abs(r.out[3]), std::abs(r.out[4]), std::abs(r.out[5])});
          for (int c = 0; c < 8; ++c) {
            const double floor = c == 6 || c == 7 ? 1e-24 : c == 2 ? 0 : 1e-15 * fscale;
            EXPECT_NEAR(got[c], r.out[c], 1e-12 * std::abs(r.out[c]) + floor) << "row " << k + 1 << " column " << c + 1;
          }
          // Coulomb: |F_t| <= mu F_n, with equality while sliding
          const double ft = std::sqrt(got[3] * got[3] + got[4] * got[4] + got[5] * got[5]);
          EXPECT_LE(ft, l.friction * got[0] * (1 + 1e-12)) << "row " << k + 1;
        }
        // the closed-form static force of the file's first row
        if (!print) {
          const contact::ContactForce f0 = [&] {
            double hh[Law::history_size] = {}, d = 0;
            const Row& r = g.rows[0];
            return l.force({{r.in[1], r.in[2], r.in[3]}, r.in[0], {0, 0, 0}}, pc, hh, dt, d);
          }();
          EXPECT_NEAR(f0.elastic, g.number("static_force"), g.number("static_tolerance")) << "static force of row 1";
        }
      },
      law);
}

INSTANTIATE_TEST_SUITE_P(Laws, ContactLawGolden, ::testing::ValuesIn(golden_files()),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

TEST(ContactLawGoldenFiles, EveryRegisteredLawHasOneAndEveryFileNamesALaw) {
  std::vector<std::string> keys;
  contact::for_each_law([&](auto t) { keys.emplace_back(decltype(t)::type::key); });
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(golden_files(), keys);
}

TEST(ContactLawGolden, HertzStaticForceIsTheClosedFormAndThePeersValue) {
  // two 1.7 mm spheres of E = 70 GPa, nu = 0.2 at 1 um: 4/3 E* sqrt(R*) delta^1.5 = 1.00214 N
  // (LAMMPS granular hertz/material and LIGGGHTS hertz print 1.002144, reference/lammps/README.md)
  const contact::HertzMindlin l = contact::HertzMindlin::make(70e9, 0.2, 70e9, 0.2, 0.2, 0.5);
  const double e_star = 70e9 / (2 * (1 - 0.2 * 0.2)), r_star = 0.85e-3 / 2, delta = 1e-6;
  double h[contact::HertzMindlin::history_size] = {}, d = 0;
  const contact::ContactForce f = l.force({{1, 0, 0}, delta, {0, 0, 0}}, l.pair_constants(r_star, 1e-6), h, 1e-7, d);
  EXPECT_NEAR(f.elastic, 4.0 / 3.0 * e_star * std::sqrt(r_star) * std::pow(delta, 1.5), 1e-12 * f.elastic);
  EXPECT_NEAR(f.normal, 1.002144, 5e-7);
  EXPECT_EQ(d, 0.0);  // at rest: no damping work
}

}  // namespace
