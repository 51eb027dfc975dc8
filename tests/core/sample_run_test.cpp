#include <gtest/gtest.h>

#include <filesystem>

#include "core/run_io.hpp"
#include "sample_data/generator/sample_run.hpp"

namespace tx {
namespace {

// The committed sample run is what the generator in the repo makes (regenerate with
// build/sample_data/generator/make_sample_run sample_data/sample_run.h5).
TEST(SampleRun, CommittedFileMatchesGenerator) {
  RunReader r(std::filesystem::path(TX_SOURCE_DIR) / "sample_data/sample_run.h5");
  const sample::LatticeSpec spec;
  ASSERT_EQ(r.frame_count(), spec.deviator.size());
  for (std::size_t k = 0; k < r.frame_count(); ++k) {
    const Frame a = r.frame(k), b = sample::lattice_frame(spec, static_cast<int>(k));
    EXPECT_EQ(a.grains.position, b.grains.position);
    EXPECT_EQ(a.group(ForceGroup::grain_grain)->force, b.group(ForceGroup::grain_grain)->force);
  }
}

// The lattice is in exact equilibrium: per grain, the forces of all groups sum to zero, and
// the boundary Love-Weber sum gives diag(p, p, p + q) * V (compression positive).
TEST(SampleRun, LatticeIsInExactEquilibrium) {
  const sample::LatticeSpec spec;
  const Frame f = sample::lattice_frame(spec, 2);
  Matrix3X net = Matrix3X::Zero(3, static_cast<Eigen::Index>(f.grains.size()));
  Eigen::Matrix3d boundary = Eigen::Matrix3d::Zero();
  for (const auto& [g, fs] : f.groups) {
    for (std::size_t c = 0; c < fs.size(); ++c) {
      const auto k = static_cast<Eigen::Index>(c);
      net.col(fs.body[c]) += fs.force.col(k);
      if (g == ForceGroup::grain_grain)
        net.col(fs.other[c]) -= fs.force.col(k);
      else
        boundary += fs.force.col(k) * fs.point.col(k).transpose();
    }
  }
  EXPECT_LT(net.cwiseAbs().maxCoeff(), 1e-12);
  // Volume of the box through the external contact points.
  const double lx = f.group(ForceGroup::membrane_grain)->point.row(0).maxCoeff() -
                    f.group(ForceGroup::membrane_grain)->point.row(0).minCoeff();
  const double h = f.platens->top_z - f.platens->bottom_z;
  const Eigen::Matrix3d sigma = -boundary / (lx * lx * h);
  EXPECT_NEAR(sigma(0, 0), spec.pressure, 1e-9 * spec.pressure);
  EXPECT_NEAR(sigma(2, 2), spec.pressure + spec.deviator[2], 1e-9 * spec.pressure);
  EXPECT_NEAR(sigma(0, 1), 0.0, 1e-9);
}

}  // namespace
}  // namespace tx
