// Rigid clump rotation (NO_SQUISH): conservation for a torque-free asymmetric body, the Euler
// equations (RK4 reference and the symmetric top's precession), dL/dt = tau, the member seam.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "sim/clump/clump_bodies.hpp"
#include "sim/clump/rigid_body.hpp"

namespace {
using namespace tx::sim::clump;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kRho = 2650;

/// An asymmetric clump of 1 mm scale (principal moments all different).
ClumpTemplate asymmetric() {
  return make_template("asym", {{Vector3d(0, 0, 0), 1.0},
                                {Vector3d(0.9, 0.3, 0.1), 0.7},
                                {Vector3d(-0.6, 0.8, -0.2), 0.6},
                                {Vector3d(0.2, -0.7, 0.6), 0.5},
                                {Vector3d(1.5, 0.6, -0.4), 0.4}})
      .scaled(1e-3);
}

RigidBody spinning(const ClumpTemplate& t, const Vector3d& w_world) {
  RigidBody b = RigidBody::of_template(t, kRho, Vector3d(0.01, 0.02, 0.03),
                                       Quaterniond(Eigen::AngleAxisd(0.4, Vector3d(1, 1, 0).normalized())));
  b.set_angular_velocity_world(w_world);
  return b;
}

void step(RigidBody& b, const Vector3d& f, const Vector3d& tau, double dt) {
  half_kick(b, f, tau, dt);
  drift(b, dt);
  half_kick(b, f, tau, dt);
}

/// Euler's equations in the body frame, I dw/dt = (I w) x w, one classical RK4 step.
Vector3d euler_rk4(const Vector3d& w, const Vector3d& inertia, double h) {
  const auto f = [&](const Vector3d& u) { return Vector3d(inertia.cwiseProduct(u).cross(u).cwiseQuotient(inertia)); };
  const Vector3d k1 = f(w), k2 = f(w + 0.5 * h * k1), k3 = f(w + 0.5 * h * k2), k4 = f(w + h * k3);
  return w + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
}

TEST(ClumpRotation, TorqueFreeAsymmetricClumpConservesEnergyAndAngularMomentum) {
  const ClumpTemplate t = asymmetric();
  ASSERT_GT(t.inertia[1] - t.inertia[0], 0.05 * t.inertia[1]);
  ASSERT_GT(t.inertia[2] - t.inertia[1], 0.05 * t.inertia[2]);
  // spin near the unstable middle axis: the body tumbles, the hardest case for the integrator
  RigidBody b = spinning(t, Vector3d(3, 200, 5));
  const double dt = 8e-6;  // |w| dt = 1.6e-3: measured 1.7e-7 (4e-8 at half the step: second order)
  const double e0 = b.kinetic_energy();
  const Vector3d l0 = b.angular_momentum_world();
  double de = 0, dl = 0;
  for (int i = 0; i < 100000; ++i) {
    step(b, Vector3d::Zero(), Vector3d::Zero(), dt);
    de = std::max(de, std::abs(b.kinetic_energy() - e0) / e0);
    dl = std::max(dl, (b.angular_momentum_world() - l0).norm() / l0.norm());
  }
  EXPECT_LT(de, 1e-6);
  EXPECT_LT(dl, 1e-12);  // each free rotation keeps L (world): round-off only
  EXPECT_NEAR(b.orientation.norm(), 1.0, 1e-14);
  // it did tumble: the body-frame momentum moved far from where it started
  EXPECT_GT((b.angular_momentum - b.inertia.cwiseProduct(b.orientation.conjugate() * Vector3d(3, 200, 5))).norm(), 0);
  RigidBody ref = spinning(t, Vector3d(3, 200, 5));
  EXPECT_GT((b.angular_velocity_body() - ref.angular_velocity_body()).norm(), 0.1 * ref.angular_velocity_body().norm());
}

TEST(ClumpRotation, AngularVelocityFollowsEulerEquationsWithSecondOrderError) {
  const ClumpTemplate t = asymmetric();
  const double duration = 0.02;  // several tumbles at |w| = 200 rad/s
  Vector3d w_ref = spinning(t, Vector3d(3, 200, 5)).angular_velocity_body();
  for (int i = 0; i < 200000; ++i) w_ref = euler_rk4(w_ref, t.inertia, duration / 200000);
  double prev = INFINITY;
  for (int n : {2500, 5000, 10000}) {
    RigidBody b = spinning(t, Vector3d(3, 200, 5));
    for (int i = 0; i < n; ++i) step(b, Vector3d::Zero(), Vector3d::Zero(), duration / n);
    const double err = (b.angular_velocity_body() - w_ref).norm() / w_ref.norm();
    if (n == 10000) {
      EXPECT_LT(err, 5e-8);  // measured 1.25e-8 (2e-7 at n = 2500)
    }
    EXPECT_LT(err, 0.3 * prev) << n;  // second order: halving dt divides the error by ~4
    prev = err;
  }
}

TEST(ClumpRotation, SymmetricTopPrecessesAtTheEulerRate) {
  // two equal overlapping spheres: I0 about the axis, I1 = I2 across it
  const ClumpTemplate t = make_template("pair", {{Vector3d(0, 0, 0), 1e-3}, {Vector3d(1.2e-3, 0, 0), 1e-3}});
  ASSERT_NEAR(t.inertia[1], t.inertia[2], 1e-12 * t.inertia[2]);
  RigidBody b = RigidBody::of_template(t, kRho, Vector3d::Zero());
  const Vector3d w0(150, 40, -25);  // body frame
  b.angular_momentum = b.inertia.cwiseProduct(w0);
  const double omega_p = (b.inertia[1] - b.inertia[0]) / b.inertia[1] * w0[0];  // body-frame precession rate
  const double dt = 1e-6;
  for (int i = 1; i <= 20000; ++i) {
    step(b, Vector3d::Zero(), Vector3d::Zero(), dt);
    if (i % 5000) continue;
    const double a = omega_p * i * dt, c = std::cos(a), s = std::sin(a);
    const Vector3d expected(w0[0], w0[1] * c + w0[2] * s, w0[2] * c - w0[1] * s);
    EXPECT_LT((b.angular_velocity_body() - expected).norm(), 1e-8 * w0.norm()) << i;  // measured 8e-10
  }
}

TEST(ClumpRotation, ConstantTorqueAndForceGiveExactMomenta) {
  const ClumpTemplate t = asymmetric();
  RigidBody b = spinning(t, Vector3d(20, -10, 30));
  b.velocity = Vector3d(0.1, 0, -0.2);
  const Vector3d l0 = b.angular_momentum_world(), x0 = b.position, v0 = b.velocity;
  const Vector3d tau(2e-9, -1e-9, 3e-9), f(1e-4, 2e-4, -5e-5);
  const double dt = 1e-6;
  const int n = 20000;
  for (int i = 0; i < n; ++i) step(b, f, tau, dt);
  const double time = n * dt;
  const Vector3d l_expected = l0 + tau * time;
  EXPECT_LT((b.angular_momentum_world() - l_expected).norm(), 1e-10 * l_expected.norm());  // dL/dt = tau
  EXPECT_LT((b.velocity - (v0 + f / b.mass * time)).norm(), 1e-10 * b.velocity.norm());
  const Vector3d x_expected = x0 + v0 * time + 0.5 * f / b.mass * time * time;
  EXPECT_LT((b.position - x_expected).norm(), 1e-12 + 1e-10 * (x_expected - x0).norm());
}

TEST(ClumpRotation, LocalDampingBooksWhatItTakes) {
  const ClumpTemplate t = asymmetric();
  RigidBody b = spinning(t, Vector3d(20, -10, 30));
  b.velocity = Vector3d(0.1, 0, -0.2);
  // a stiff spring to the origin on the centre and a torsion spring: energy stored + kinetic
  // + damping dissipation is constant up to the Verlet error
  const double k = 50, kr = 1e-7, dt = 1e-6, alpha = 0.3;
  const auto rot_vec = [](const Quaterniond& q) {
    const Eigen::AngleAxisd aa(q);
    return Vector3d(aa.angle() * aa.axis());
  };
  const auto energy = [&](const RigidBody& s) {
    return s.kinetic_energy() + 0.5 * k * s.position.squaredNorm() + 0.5 * kr * rot_vec(s.orientation).squaredNorm();
  };
  const double e0 = energy(b);
  double diss = 0;
  for (int i = 0; i < 20000; ++i) {
    diss += half_kick(b, -k * b.position, -kr * rot_vec(b.orientation), dt, alpha);
    drift(b, dt);
    diss += half_kick(b, -k * b.position, -kr * rot_vec(b.orientation), dt, alpha);
  }
  EXPECT_GT(diss, 0.5 * e0);  // it damped most of the motion
  EXPECT_NEAR(energy(b) + diss, e0, 2e-3 * e0);
}

TEST(ClumpRotation, SmallestGrainUsesTheSmallestMemberAndEffectiveMass) {
  const ClumpTemplate one = make_template("one", {{Vector3d(0.5, 0, 0), 2e-3}});
  const tx::sim::contact::SmallestGrain g1 = clump_smallest_grain({one}, kRho);
  EXPECT_NEAR(g1.radius, 2e-3, 1e-15);
  EXPECT_NEAR(g1.mass, kRho * 4.0 / 3.0 * M_PI * 8e-9, 1e-12 * g1.mass);  // a sphere: its mass
  const ClumpTemplate t = asymmetric();
  const tx::sim::contact::SmallestGrain g = clump_smallest_grain({one, t}, kRho),
                                        gm = clump_smallest_grain({one, t}, kRho, true);
  EXPECT_NEAR(g.radius, 0.4e-3, 1e-15);
  EXPECT_NEAR(gm.mass, kRho * t.volume, 1e-12 * gm.mass);
  EXPECT_LT(g.mass, 0.9 * gm.mass);  // end members see less than the body's mass
}

TEST(ClumpBodies, MembersFollowTheBodyAndLoadsReduceWithEqualPower) {
  const std::vector<ClumpTemplate> ts{asymmetric(), make_template("one", {{Vector3d::Zero(), 1e-3}})};
  std::vector<RigidBody> bodies{spinning(ts[0], Vector3d(20, -10, 30)), spinning(ts[1], Vector3d(1, 2, 3))};
  bodies[0].velocity = Vector3d(0.1, 0.2, 0.3);
  bodies[1].position = Vector3d(0.05, 0, 0);
  const ClumpMembers m = members_of(ts, {0, 1});
  ASSERT_EQ(m.size(), ts[0].members.size() + 1);
  tx::Matrix3X x, v, w;
  place_members(bodies, m, x, v, w);
  // rigid: member distances to the body centre are those of the template
  for (Eigen::Index k = 0; k < x.cols(); ++k)
    EXPECT_NEAR((x.col(k) - bodies[static_cast<std::size_t>(m.body[k])].position).norm(), m.local.col(k).norm(), 1e-15);
  tx::Matrix3X f = tx::Matrix3X::Random(3, x.cols()), t = 1e-4 * tx::Matrix3X::Random(3, x.cols()), bf, bt;
  reduce_member_loads(bodies, m, x, f, t, bf, bt);
  double p_members = 0, p_bodies = 0;
  for (Eigen::Index k = 0; k < x.cols(); ++k) p_members += f.col(k).dot(v.col(k)) + t.col(k).dot(w.col(k));
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    const auto c = static_cast<Eigen::Index>(b);
    p_bodies += bf.col(c).dot(bodies[b].velocity) + bt.col(c).dot(bodies[b].angular_velocity_world());
  }
  EXPECT_NEAR(p_bodies, p_members, 1e-12 * std::abs(p_members));
  EXPECT_LT((bf.col(1) - f.col(x.cols() - 1)).norm(), 1e-15);  // a one-sphere body: its member's force
}

}  // namespace
