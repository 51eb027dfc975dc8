// Generation control (issue 24): the growth servo, the jam test on quasi-static measures, the
// end of generation, the isostatic coordination and the densest-packing estimate.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <map>

#include "sim/dem_system.hpp"
#include "sim/driver.hpp"
#include "sim/driver/generation_control.hpp"
#include "sim/rigid_cylinder.hpp"

namespace {
using tx::sim::GenerationControl;
using tx::sim::GenerationSettings;
using tx::sim::PackingSample;
using Event = GenerationControl::Event;
using Phase = GenerationControl::Phase;

GenerationSettings settings() {
  GenerationSettings s;
  s.placement_scale = 0.7;
  s.growth_steps = 1000;  // full rate 3e-4 per step
  s.compaction_stress = 1e5;
  s.handover_stress = 1e3;
  s.void_ratio = 0.6;
  s.window_steps = 500;
  s.probe_steps = 200;
  s.settle_steps = 2000;
  s.max_growth_steps = 50000;
  return s;
}

PackingSample sample(double stress, double e, double zm = -1, double kinetic = 0) {
  PackingSample p;
  p.mean_stress = stress;
  p.void_ratio = e;
  p.kinetic_stress = kinetic;
  p.mechanical_coordination = zm;
  p.coordination = zm;
  return p;
}

TEST(GenerationControl, GrowthRateFollowsTheMeasuredStress) {
  GenerationControl free(settings()), held(settings()), over(settings());
  for (int k = 0; k < 400; ++k) {  // long against the 50-step stress average
    free.update(sample(0, 1.0), -1);
    held.update(sample(1e5, 1.0), -1);
    over.update(sample(2e5, 1.0), -1);
  }
  const double rate = 0.3 / 1000;
  EXPECT_NEAR(free.radius_factor(), 0.7 + 400 * rate, 1e-12);  // full rate while nothing carries stress
  // at sigma_c the growth stops (the 50-step average starts at 0: a little growth first)
  GenerationControl probe(settings());
  for (int k = 0; k < 400; ++k) probe.update(sample(1e5, 1.0), -1);
  const double f = probe.radius_factor();
  for (int k = 0; k < 50; ++k) probe.update(sample(1e5, 1.0), -1);
  EXPECT_NEAR(probe.radius_factor(), f, 50 * rate * 1e-3);
  EXPECT_GT(held.radius_factor(), 0.7);
  EXPECT_LT(held.radius_factor(), 0.7 + 50 * rate);
  EXPECT_DOUBLE_EQ(over.radius_factor(), 0.7);  // above sigma_c it shrinks (not below placement)
}

TEST(GenerationControl, AStressPeakDoesNotEndTheGrowth) {
  // the old driver stopped the growth on one sample of stress > p with 4 contacts per grain
  GenerationControl c(settings());
  Event last = Event::none;
  int jams = 0;
  for (int k = 0; k < 5000 && last != Event::reached_void_ratio; ++k) {
    const bool peak = k % 250 < 20;  // bursts of 20 steps at 2 sigma_c, isostatic-looking
    last = c.update(sample(peak ? 2e5 : 0, 1.0 - 1e-5 * k, peak ? 6.5 : 2.0), -1);
    jams += last == Event::jammed;
  }
  EXPECT_EQ(jams, 0);
  EXPECT_EQ(last, Event::reached_void_ratio);
  EXPECT_FALSE(c.jammed());
  EXPECT_DOUBLE_EQ(c.radius_factor(), 1.0);
}

TEST(GenerationControl, StressThatRelaxesWhenTheGrowthPausesIsNotAJam) {
  // at sigma_c, not densifying, but the stress is driven by the growth: it falls while paused
  GenerationControl c(settings());
  bool probed = false;
  for (int k = 0; k < 3000; ++k) {
    const double stress = c.phase() == Phase::probing ? 1e3 : 1e5;
    probed |= c.phase() == Phase::probing;
    ASSERT_NE(c.update(sample(stress, 0.7, 5.5), -1), Event::jammed) << k;
  }
  EXPECT_TRUE(probed);
  EXPECT_FALSE(c.jammed());
}

TEST(GenerationControl, IsostaticPackingHoldingItsStressIsJammedThenUnloadedAndSettled) {
  GenerationControl c(settings());
  Event ev = Event::none;
  int k = 0;
  // a jammed packing: its stress follows the radius factor (stiff) above the jam at f = 0.9
  auto stress_of = [](double f) { return f > 0.9 ? 1e5 * std::pow((f - 0.9) / 2e-3, 1.5) : 0.0; };
  for (; k < 20000 && ev != Event::jammed; ++k) ev = c.update(sample(stress_of(c.radius_factor()), 0.65, 6.1), -1);
  ASSERT_EQ(ev, Event::jammed) << "after " << k << " steps";
  EXPECT_TRUE(c.jammed());
  EXPECT_EQ(c.phase(), Phase::decompressing);
  EXPECT_NEAR(c.jam_void_ratio(), 0.65, 1e-12);
  EXPECT_GT(c.jam_mean_stress(), 0.3e5);
  // unloading to sigma_h = 1e3 Pa: radius factor down to where the stress is sigma_h
  for (; k < 60000 && c.phase() == Phase::decompressing; ++k)
    c.update(sample(stress_of(c.radius_factor()), 0.65, 6.1), -1);
  ASSERT_EQ(c.phase(), Phase::settling);
  EXPECT_LE(stress_of(c.radius_factor()), 1e3);
  EXPECT_GT(stress_of(c.radius_factor()), 0.5e3);  // unloaded to about sigma_h, not off its contacts
  // settling ends on the equilibrium test (well posed: the packing carries sigma_h)
  ev = c.update(sample(1e3, 0.65, 6.1), 0.5);
  EXPECT_EQ(ev, Event::none);
  ev = c.update(sample(1e3, 0.65, 6.1), 0.005);
  EXPECT_EQ(ev, Event::done);
  EXPECT_THAT(c.end_note(), ::testing::HasSubstr("equilibrium"));
}

TEST(GenerationControl, LoosePackingAtE0EndsAtOnceAndSettlingIsBounded) {
  GenerationControl loose(settings());
  Event ev = Event::none;
  int k = 0;
  for (; k < 5000 && ev != Event::reached_void_ratio; ++k) ev = loose.update(sample(0, 0.9), -1);
  EXPECT_EQ(ev, Event::reached_void_ratio);
  EXPECT_EQ(loose.update(sample(0, 0.9), -1), Event::done);  // nothing to equilibrate
  EXPECT_THAT(loose.end_note(), ::testing::HasSubstr("carries no stress"));
  // a packing that never reaches the equilibrium tolerance is handed over after settle_steps
  GenerationControl busy(settings());
  for (k = 0; k < 5000 && busy.phase() == Phase::growing; ++k) busy.update(sample(0, 0.9), -1);
  int settled = 0;
  while (busy.phase() == Phase::settling && settled < 10000) busy.update(sample(5e4, 0.9), 0.5), ++settled;
  EXPECT_EQ(busy.phase(), Phase::done);
  EXPECT_EQ(settled, 2000);
}

TEST(GenerationControl, RestartStateContinuesTheSameArithmetic) {
  GenerationControl a(settings());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 2e5);
  std::vector<PackingSample> s;
  for (int k = 0; k < 3000; ++k) s.push_back(sample(u(rng), 0.7, k % 100 == 0 ? 6.2 : -1));
  for (int k = 0; k < 1500; ++k) a.update(s[k], -1);
  std::map<std::string, double> saved;
  a.save(saved);
  EXPECT_EQ(saved.count("generation.radius_factor"), 1u);
  GenerationControl b(settings());
  ASSERT_TRUE(b.load(saved, "test"));
  for (int k = 1500; k < 3000; ++k) {
    ASSERT_EQ(a.update(s[k], -1), b.update(s[k], -1));
    ASSERT_EQ(a.radius_factor(), b.radius_factor());
  }
  EXPECT_EQ(a.phase(), b.phase());
}

TEST(GenerationControl, DensestPackingEstimate) {
  // one size: the random close packing of monodisperse frictionless spheres, 0.634
  const auto mono = tx::sim::densest_random_packing(1.7e-3, 1.0, 1e3, 1e3);
  EXPECT_NEAR(mono.bulk_void_ratio, 1 / 0.634 - 1, 1e-12);
  EXPECT_NEAR(mono.void_ratio, mono.bulk_void_ratio, 1e-5);  // walls 1 km away
  // the grading's polydispersity from the closed-form moments equals that of drawn diameters
  const std::vector<double> d = tx::sim::sample_diameters(1.7e-3, 1.34, 400000, 5);
  double m1 = 0, m2 = 0;
  for (double x : d) m1 += x, m2 += x * x;
  m1 /= static_cast<double>(d.size());
  m2 /= static_cast<double>(d.size());
  const double delta = std::sqrt(m2 - m1 * m1) / m1;
  const auto paper = tx::sim::densest_random_packing(1.7e-3, 1.34, 38e-3, 76e-3);
  EXPECT_NEAR(1 / (1 + paper.bulk_void_ratio), 0.634 + 0.0658 * delta, 2e-5);
  // walls loosen: a narrower sample of the same grains is looser
  const auto narrow = tx::sim::densest_random_packing(1.7e-3, 1.34, 16.3e-3, 32.6e-3);
  EXPECT_GT(narrow.void_ratio, paper.void_ratio);
  EXPECT_GT(paper.void_ratio, paper.bulk_void_ratio);
  EXPECT_NEAR(paper.diameter_ratio, 38.0 / 1.7, 1e-12);
}

// A periodic simple cubic lattice of touching grains: every grain has 6 contacts.
struct Lattice {
  tx::sim::DemSystem dem;
  std::unique_ptr<tx::sim::RigidServoCylinder> wall;
  Lattice(int n, const std::vector<Eigen::Vector3d>& extra_centres, const std::vector<double>& extra_radii,
          int skip = -1) {
    const double r = 0.85e-3, a = 2 * r * (1 - 1e-4);  // slight overlap
    tx::sim::DemSystem::Config c;
    c.grain_grain = tx::sim::contact::HertzMindlin::make(70e9, 0.2, 70e9, 0.2, 0.0, 1.0);
    c.grain_platen = c.grain_grain;
    c.skin = 0.2 * r;
    c.bottom_platen = c.top_platen = false;
    c.periodic = true;
    c.box_lo = Eigen::Vector3d::Zero();
    c.box_hi = Eigen::Vector3d::Constant(n * a);
    dem.set_config(c);
    std::vector<Eigen::Vector3d> x;
    std::vector<double> rad;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          x.emplace_back((i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a);
          rad.push_back(r);
        }
    if (skip >= 0) x.erase(x.begin() + skip), rad.erase(rad.begin() + skip);
    for (std::size_t e = 0; e < extra_centres.size(); ++e) x.push_back(extra_centres[e]), rad.push_back(extra_radii[e]);
    tx::Matrix3X pos(3, static_cast<Eigen::Index>(x.size()));
    Eigen::VectorXd rr(static_cast<Eigen::Index>(x.size())), m(static_cast<Eigen::Index>(x.size()));
    for (std::size_t i = 0; i < x.size(); ++i)
      pos.col(static_cast<Eigen::Index>(i)) = x[i], rr[static_cast<Eigen::Index>(i)] = rad[i];
    m.setConstant(6.8e-6);
    dem.set_grains(pos, rr, m);
    dem.compute_forces(1e-8, true);
    tx::sim::RigidCylinderParams p;
    p.radius = 1.0;  // far away: no wall contacts
    wall = std::make_unique<tx::sim::RigidServoCylinder>(
        p, tx::sim::contact::HertzMindlin::make(70e9, 0.2, 210e9, 0.3, 0, 1.0));
  }
  double zm() const { return tx::sim::mechanical_coordination(dem, *wall); }
  double a() const { return 2 * 0.85e-3 * (1 - 1e-4); }
};

TEST(GenerationControl, MechanicalCoordinationIsIsostaticCountWithoutRattlers) {
  const int n = 4, N = n * n * n;
  EXPECT_DOUBLE_EQ(Lattice(n, {}, {}).zm(), 6.0);
  // a vacancy: its 6 neighbours keep 5 contacts each
  EXPECT_NEAR(Lattice(n, {}, {}, 21).zm(), (6.0 * N - 12) / (N - 1), 1e-12);
  const double a = Lattice(n, {}, {}).a();
  const Eigen::Vector3d centre(a, a, a);  // a cube centre of the lattice, 0.866 a from 8 grains
  // a small grain there touches nothing: a rattler, excluded (the raw coordination is 6 N / (N + 1))
  EXPECT_DOUBLE_EQ(Lattice(n, {centre}, {0.5 * 0.85e-3}).zm(), 6.0);
  // a grain touching the 8 corners: 8 more contacts at both ends over N + 1 grains
  EXPECT_NEAR(Lattice(n, {centre}, {0.8662 * a - 0.85e-3 + 1e-7}).zm(), (6.0 * N + 16) / (N + 1), 1e-12);
  // two grains touching only each other (in a cube centre): both rattlers
  const double rs = 0.2 * 0.85e-3;
  EXPECT_DOUBLE_EQ(Lattice(n, {centre, centre + Eigen::Vector3d(2 * rs * (1 - 1e-3), 0, 0)}, {rs, rs}).zm(), 6.0);
}

}  // namespace
