// Dynamics of the grain system: energy of an elastic collision, Coulomb sliding, stability guard.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "sim/dem_system.hpp"
#include "sim/driver.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace {
using tx::sim::DemSystem;
using PairLaw = tx::sim::contact::HertzMindlin;

DemSystem pair_system(const PairLaw& law, double gap, double speed) {
  DemSystem d;
  DemSystem::Config c;
  c.grain_grain = law;
  c.grain_platen = law;
  c.skin = 2e-4;
  c.bottom_platen = c.top_platen = false;
  d.set_config(c);
  const double r = 0.85e-3;
  tx::Matrix3X x(3, 2);
  x.col(0) = Eigen::Vector3d(0, 0, 0);
  x.col(1) = Eigen::Vector3d(2 * r + gap, 0, 0);
  Eigen::VectorXd rad(2), m(2);
  rad << r, r;
  m << 6.8e-6, 6.8e-6;
  d.set_grains(x, rad, m);
  d.velocity(0, 0) = speed / 2;
  d.velocity(0, 1) = -speed / 2;
  return d;
}

TEST(DemSystem, ElasticHeadOnCollisionConservesEnergy) {
  const PairLaw law = PairLaw::make(70e9, 0.2, 70e9, 0.2, 0.2, 1.0);  // restitution 1: no damping
  DemSystem d = pair_system(law, 1e-5, 0.2);
  const double e0 = d.kinetic_energy();
  const double dt = 2e-9;
  d.compute_forces(dt);
  double emin = e0;
  int steps = 0;
  for (; steps < 200000; ++steps) {
    d.kick_drift(dt);
    d.compute_forces(dt);
    d.kick(dt);
    emin = std::min(emin, d.kinetic_energy());
    if (steps > 100 && d.velocity(0, 0) < 0 && d.force.col(0).norm() == 0) break;
  }
  ASSERT_LT(steps, 200000);
  EXPECT_LT(emin, 0.5 * e0);  // a real collision happened
  EXPECT_NEAR(d.kinetic_energy(), e0, 1e-6 * e0);
  EXPECT_NEAR(d.velocity(0, 0), -0.1, 1e-6 * 0.1);      // velocities exchanged
  EXPECT_NEAR(d.dissipated_energy(), 0.0, 1e-14 * e0);  // round-off of the spring bookkeeping
}

TEST(DemSystem, DampedCollisionHasRequestedRestitution) {
  const PairLaw law = PairLaw::make(70e9, 0.2, 70e9, 0.2, 0.0, 0.5);
  DemSystem d = pair_system(law, 1e-5, 0.2);
  const double dt = 2e-9;
  d.compute_forces(dt);
  for (int s = 0; s < 200000; ++s) {
    d.kick_drift(dt);
    d.compute_forces(dt);
    d.kick(dt);
    if (s > 100 && d.velocity(0, 0) < 0 && d.force.col(0).norm() == 0) break;
  }
  // LIGGGHTS measures 0.49946 for this law without the no-attraction clamp (reference/liggghts/
  // README); the clamp removes the damping while the spheres separate, so e is a bit higher
  const double e = -d.velocity(0, 0) / 0.1;
  EXPECT_GT(e, 0.5);
  EXPECT_LT(e, 0.6);
  const double e0 = 2 * 0.5 * 6.8e-6 * 0.01;
  // energy audit closes (the spheres may still overlap while the clamp holds F_n at 0)
  EXPECT_NEAR(d.kinetic_energy() + d.dissipated_energy() + d.elastic_energy(), e0, 1e-3 * e0);
}

TEST(DemSystem, TangentialSpringReachesCoulombLimitAndSlides) {
  const double mu = 0.3;
  const PairLaw law = PairLaw::make(70e9, 0.2, 70e9, 0.2, mu, 1.0);
  const double overlap = 2e-6, r = 0.85e-3;
  DemSystem d = pair_system(law, -overlap, 0.0);
  const double vt = 1e-3, dt = 1e-7;
  d.velocity(1, 1) = vt;  // grain 1 slides along +y relative to grain 0 (positions held fixed)
  const double rstar = r / 2, a = std::sqrt(rstar * overlap);
  const double fn = 4.0 / 3.0 * law.e_star * a * overlap, kt = 8 * law.g_star * a;
  const int stick_steps = static_cast<int>(mu * fn / (kt * vt * dt));
  ASSERT_GT(stick_steps, 20);
  double prev_diss = 0;
  for (int s = 1; s <= 3 * stick_steps; ++s) {
    d.compute_forces(dt);
    const double ft = std::abs(d.force(1, 0));  // tangential force on grain 0 (along y)
    EXPECT_NEAR(d.force(0, 0), -fn, 1e-9 * fn);
    if (s < stick_steps - 1) {
      EXPECT_NEAR(ft, kt * vt * dt * s, 1e-9 * kt * vt * dt * s) << s;  // elastic: k_t xi
      // sticking: the work on the spring is its stored energy, nothing dissipated (round-off)
      EXPECT_NEAR(d.dissipated_energy(), 0.0, 1e-12 * 0.5 * kt * std::pow(vt * dt * s, 2)) << s;
    } else if (s > stick_steps + 1) {
      EXPECT_NEAR(ft, mu * fn, 1e-12 * mu * fn) << s;  // Coulomb limit, sliding
      EXPECT_GT(d.dissipated_energy(), prev_diss);     // slip dissipates
    }
    EXPECT_GT(d.force(1, 0), 0.0);  // friction on grain 0 drags it along +y (with grain 1)
    prev_diss = d.dissipated_energy();
  }
  // sliding dissipation per step: the work of the Coulomb force, mu F_n v_t dt (the spring's
  // work over the increment less its unchanged stored energy)
  const double before = d.dissipated_energy();
  d.compute_forces(dt);
  EXPECT_NEAR(d.dissipated_energy() - before, mu * fn * vt * dt, 1e-9 * mu * fn * vt * dt);
}

TEST(DemSystem, SlidingGrazingContactStoresNoMoreThanTheCapInItsSpring) {
  // A 1 nm overlap sliding at 0.1 m/s with tangential damping: the force is capped at mu F_n,
  // and the spring left behind must carry no more than that cap. (The spring used to keep the
  // dashpot's share as well, -(F_t + gamma_t v_t) / k_t: xi ~ 1 / sqrt(a), 20 um on a nm
  // overlap, and the energy budget jumped by 1e-5 J when the overlap grew.)
  const double mu = 0.2;
  const PairLaw law = PairLaw::make(70e9, 0.2, 70e9, 0.2, mu, 0.5);
  const double overlap = 1e-9, r = 0.85e-3, dt = 1e-8;
  DemSystem d = pair_system(law, -overlap, 0.0);
  d.velocity(1, 1) = 0.1;
  d.compute_forces(dt);
  const double rstar = r / 2, a = std::sqrt(rstar * overlap);
  const double fn = 4.0 / 3.0 * law.e_star * a * overlap, kt = 8 * law.g_star * a;
  EXPECT_NEAR(std::abs(d.force(1, 0)), mu * fn, 1e-9 * mu * fn);  // sliding from the first step
  const double normal_energy = 0.4 * fn * overlap, cap_energy = 0.5 * (mu * fn) * (mu * fn) / kt;
  EXPECT_LE(d.elastic_energy() - normal_energy, cap_energy * (1 + 1e-9));
  EXPECT_GT(d.elastic_energy() - normal_energy, 0.99 * cap_energy);
}

TEST(DemSystem, StabilityGuardCatchesBlowUp) {
  // grains starting at 40 % overlap with a timestep 100x too large: the run explodes
  const PairLaw law = PairLaw::make(70e9, 0.2, 70e9, 0.2, 0.2, 1.0);
  DemSystem d = pair_system(law, -0.4 * 0.85e-3, 0.0);
  const double dt = 5e-6, limit = 0.05 * 0.85e-3 / dt;
  d.compute_forces(dt);
  std::int64_t caught = -1;
  std::string msg;
  for (int s = 1; s <= 10 && caught < 0; ++s) {
    d.kick_drift(dt);
    d.compute_forces(dt);
    d.kick(dt);
    try {
      tx::sim::check_stability(d, s, dt, limit, "grains starting with large overlaps");
    } catch (const tx::sim::SimulationError& e) {
      caught = e.step();
      msg = e.what();
      EXPECT_GE(e.grain(), 0);
    }
  }
  ASSERT_GE(caught, 1);
  EXPECT_LE(caught, 3);  // within a few steps
  EXPECT_NE(msg.find("step " + std::to_string(caught)), std::string::npos) << msg;
  EXPECT_NE(msg.find("grain "), std::string::npos) << msg;
  EXPECT_NE(msg.find("likely cause: grains starting with large overlaps"), std::string::npos) << msg;
}

TEST(DemSystem, GuardReportsNaN) {
  const PairLaw law = PairLaw::make(70e9, 0.2, 70e9, 0.2, 0.2, 1.0);
  DemSystem d = pair_system(law, 1e-5, 0.1);
  d.velocity(2, 1) = std::nan("");
  d.compute_forces(1e-8);
  d.kick_drift(1e-8);
  try {
    tx::sim::check_stability(d, 7, 1e-8, 1e3, "test");
    FAIL() << "NaN not caught";
  } catch (const tx::sim::SimulationError& e) {
    EXPECT_EQ(e.step(), 7);
    EXPECT_EQ(e.grain(), 1);
    EXPECT_NE(std::string(e.what()).find("NaN"), std::string::npos);
  }
}

TEST(DemSystem, NeighbourListKeepsHistoryAcrossRebuilds) {
  // the same sliding contact with a forced rebuild every step gives the same force history
  const PairLaw law = PairLaw::make(70e9, 0.2, 70e9, 0.2, 0.3, 1.0);
  DemSystem a = pair_system(law, -2e-6, 0.0), b = pair_system(law, -2e-6, 0.0);
  a.velocity(1, 1) = b.velocity(1, 1) = 1e-3;
  for (int s = 0; s < 50; ++s) {
    a.compute_forces(1e-7);
    b.request_rebuild();
    b.compute_forces(1e-7);
    ASSERT_EQ(a.force(1, 0), b.force(1, 0)) << s;
  }
  EXPECT_GT(b.rebuild_count(), 40u);
}

TEST(DemSystem, PairLoopMatchesTheLawOneContactAtATime) {
  // The pair loop evaluates the law in vectorised batches of list entries; here its forces,
  // torques and dissipation over 60 steps of a dense, spinning, sliding cluster (several
  // batches of 64 list entries, sticking and sliding contacts) are checked against the law called one pair at a
  // time by brute force over all pairs, with the history kept here. Sums run in a different
  // order: equal to round-off.
  const PairLaw law = PairLaw::make(70e9, 0.2, 70e9, 0.2, 0.3, 0.5);
  DemSystem d;
  DemSystem::Config c;
  c.grain_grain = c.grain_platen = law;
  c.skin = 2e-4;
  c.bottom_platen = c.top_platen = false;
  d.set_config(c);
  const int side = 6, n = side * side * side;
  const double r0 = 0.5e-3;
  tx::Matrix3X x(3, n);
  Eigen::VectorXd rad(n), m(n);
  std::uint64_t seed = 12345;
  auto uniform = [&] {  // [0, 1), a fixed sequence
    seed = seed * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(seed >> 11) * 0x1.0p-53;
  };
  for (int q = 0; q < n; ++q) {
    rad[q] = r0 * (0.9 + 0.2 * uniform());
    m[q] = 2650 * 4.0 / 3.0 * M_PI * std::pow(rad[q], 3);
    // a lattice of spacing 1.98 r0: most neighbours overlap by up to ~10 um
    x.col(q) = 1.98 * r0 * Eigen::Vector3d(q % side, (q / side) % side, q / (side * side));
    for (int k = 0; k < 3; ++k) x(k, q) += 2e-5 * (uniform() - 0.5);
  }
  d.set_grains(x, rad, m);
  for (int q = 0; q < n; ++q)
    for (int k = 0; k < 3; ++k) {
      d.velocity(k, q) = 0.05 * (uniform() - 0.5);
      d.angular_velocity(k, q) = 200 * (uniform() - 0.5);
    }
  const double dt = 2e-8;
  std::vector<std::array<double, tx::sim::contact::kMaxHistory>> hist(static_cast<std::size_t>(n * n));
  double diss_ref = 0;
  int touching = 0, sliding = 0;
  for (int s = 0; s < 60; ++s) {
    // reference forces from this step's state (positions after the previous drift)
    tx::Matrix3X f_ref = tx::Matrix3X::Zero(3, n), t_ref = tx::Matrix3X::Zero(3, n);
    double ddiss = 0;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        double* h = hist[static_cast<std::size_t>(i * n + j)].data();
        const Eigen::Vector3d dij = d.position.col(i) - d.position.col(j);
        const double dist = dij.norm(), delta = rad[i] + rad[j] - dist;
        if (delta <= 0) {
          PairLaw::release(h, ddiss);
          continue;
        }
        tx::sim::contact::ContactGeometry g;
        const Eigen::Vector3d nrm = dij / dist;
        const double li = rad[i] - 0.5 * delta, lj = rad[j] - 0.5 * delta;
        const Eigen::Vector3d vrel = d.velocity.col(i) - d.velocity.col(j) -
                                     (li * d.angular_velocity.col(i) + lj * d.angular_velocity.col(j)).cross(nrm);
        for (int k = 0; k < 3; ++k) g.n[k] = nrm[k], g.v[k] = vrel[k];
        g.overlap = delta;
        const auto pc = law.pair_constants(rad[i] * rad[j] / (rad[i] + rad[j]), m[i] * m[j] / (m[i] + m[j]));
        const tx::sim::contact::ContactForce cf = law.force(g, pc, h, dt, ddiss);
        const Eigen::Vector3d ft(cf.t[0], cf.t[1], cf.t[2]), fc = cf.normal * nrm + ft;
        ++touching;
        if (ft.norm() > 0.999 * law.friction * cf.normal) ++sliding;
        f_ref.col(i) += fc;
        f_ref.col(j) -= fc;
        t_ref.col(i) -= li * nrm.cross(ft);
        t_ref.col(j) -= lj * nrm.cross(ft);
      }
    const double diss0 = d.dissipated_energy();
    d.compute_forces(dt);
    const double fscale = f_ref.cwiseAbs().maxCoeff(), tscale = t_ref.cwiseAbs().maxCoeff();
    ASSERT_GT(fscale, 0);
    for (int q = 0; q < n; ++q)
      for (int k = 0; k < 3; ++k) {
        ASSERT_NEAR(d.force(k, q), f_ref(k, q), 1e-12 * fscale) << "step " << s << " grain " << q;
        ASSERT_NEAR(d.torque(k, q), t_ref(k, q), 1e-12 * tscale) << "step " << s << " grain " << q;
      }
    EXPECT_NEAR(d.dissipated_energy() - diss0, ddiss, 1e-12 * (std::abs(diss0) + std::abs(ddiss)) + 1e-30)
        << "step " << s;
    diss_ref += ddiss;
    d.kick(dt);
    d.kick_drift(dt);
  }
  EXPECT_GT(touching, 60 * 2 * 64);  // more than two batches per step
  EXPECT_GT(sliding, 0);             // the Coulomb cap was exercised
  EXPECT_GT(diss_ref, 0);
}

// A packing between two platens, large enough for the threaded path (>= 1000 grains): one
// parallel region runs the pair loop, the reduction of the threads' buffers and the platen
// contacts. Two threads give the one-thread forces to round-off (the list is split between
// them, so sums run in another order), the same platen forces, and the same bits run to run.
struct PlatenRun {
  std::vector<tx::Matrix3X> force, torque;
  std::vector<double> bottom, top, stiffness, dissipated;
};
PlatenRun run_between_platens(int threads) {
#ifdef _OPENMP
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
#else
  (void)threads;
#endif
  const PairLaw law = PairLaw::make(70e9, 0.2, 70e9, 0.2, 0.3, 0.5);
  DemSystem d;
  DemSystem::Config c;
  c.grain_grain = c.grain_platen = law;
  c.skin = 2e-4;
  d.set_config(c);
  const int nx = 12, nz = 11, n = nx * nx * nz;
  const double r0 = 0.5e-3;
  tx::Matrix3X x(3, n);
  Eigen::VectorXd rad(n), m(n);
  std::uint64_t seed = 777;
  auto uniform = [&] {
    seed = seed * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(seed >> 11) * 0x1.0p-53;
  };
  for (int q = 0; q < n; ++q) {
    rad[q] = r0 * (0.95 + 0.1 * uniform());
    m[q] = 2650 * 4.0 / 3.0 * M_PI * std::pow(rad[q], 3);
    x.col(q) = 1.98 * r0 * Eigen::Vector3d(q % nx, (q / nx) % nx, q / (nx * nx));
    for (int k = 0; k < 3; ++k) x(k, q) += 2e-5 * (uniform() - 0.5);
  }
  d.set_grains(x, rad, m);
  for (int q = 0; q < n; ++q)
    for (int k = 0; k < 3; ++k) d.angular_velocity(k, q) = 100 * (uniform() - 0.5);
  d.bottom_z = -0.9 * r0;                     // the bottom layer overlaps the platen
  d.top_z = 1.98 * r0 * (nz - 1) + 0.9 * r0;  // and the top layer the top platen
  d.bottom_velocity = 0.01;                   // shearing is not needed: the platens close in
  d.top_velocity = -0.01;
  PlatenRun out;
  const double dt = 2e-8;
  d.compute_forces(dt);
  for (int s = 0; s < 30; ++s) {
    d.kick_drift(dt);
    d.move_platens(dt);
    d.compute_forces(dt);
    d.kick(dt);
    out.force.push_back(d.force);
    out.torque.push_back(d.torque);
    out.bottom.push_back(d.bottom_force.z());
    out.top.push_back(d.top_force.z());
    out.stiffness.push_back(d.bottom_stiffness() + d.top_stiffness());
    out.dissipated.push_back(d.dissipated_energy());
  }
#ifdef _OPENMP
  omp_set_num_threads(saved);
#endif
  return out;
}

TEST(DemSystem, TwoThreadsGiveTheOneThreadForcesWithPlatens) {
  const PlatenRun one = run_between_platens(1), two = run_between_platens(2), again = run_between_platens(2);
  ASSERT_EQ(one.force.size(), 30u);
  for (std::size_t s = 0; s < one.force.size(); ++s) {
    const double fscale = one.force[s].cwiseAbs().maxCoeff(), tscale = one.torque[s].cwiseAbs().maxCoeff();
    ASSERT_GT(fscale, 0);
    ASSERT_GT(tscale, 0);
    EXPECT_LT((two.force[s] - one.force[s]).cwiseAbs().maxCoeff(), 1e-9 * fscale) << "step " << s;
    EXPECT_LT((two.torque[s] - one.torque[s]).cwiseAbs().maxCoeff(), 1e-9 * tscale) << "step " << s;
    EXPECT_LT(one.bottom[s], 0);  // the grains push the bottom platen down (force on the platen)
    EXPECT_GT(one.top[s], 0);     // and the top one up
    EXPECT_NEAR(two.bottom[s], one.bottom[s], 1e-9 * std::abs(one.bottom[s])) << "step " << s;
    EXPECT_NEAR(two.top[s], one.top[s], 1e-9 * std::abs(one.top[s])) << "step " << s;
    EXPECT_NEAR(two.stiffness[s], one.stiffness[s], 1e-9 * one.stiffness[s]) << "step " << s;
    EXPECT_NEAR(two.dissipated[s], one.dissipated[s], 1e-9 * std::abs(one.dissipated[s]) + 1e-30) << "step " << s;
    // a fixed thread count reproduces itself bit for bit
    EXPECT_TRUE(two.force[s] == again.force[s] && two.torque[s] == again.torque[s]) << "step " << s;
    EXPECT_EQ(two.bottom[s], again.bottom[s]) << "step " << s;
    EXPECT_EQ(two.dissipated[s], again.dissipated[s]) << "step " << s;
  }
}

}  // namespace
