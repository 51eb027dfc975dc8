#pragma once
/// \file Generator of the tiny bundled sample run (sample_data/sample_run.h5): a simple cubic
/// lattice of equal spheres between two platens, confined laterally by rigid walls, in exact
/// static equilibrium under a lateral stress p and an axial stress p + q_k for a few deviator
/// steps q_k. Every force is known in closed form, so the analysis of this run must give zero
/// closure residual and sigma = diag(p, p, p + q_k) (compression positive) to round-off.
#include "core/run.hpp"

namespace tx::sample {

struct LatticeSpec {
  int nx = 4, ny = 4, nz = 6;    ///< grains per direction
  double radius = 1e-3;          ///< m
  double density = 2650;         ///< kg/m3
  double pressure = 60e3;        ///< lateral stress p, Pa
  double youngs_modulus = 70e9;  ///< for the (Hertz) overlaps, Pa
  double poisson_ratio = 0.2;
  std::vector<double> deviator{0, 20e3, 40e3, 60e3};  ///< q_k per frame, Pa
};

RunMeta lattice_meta(const LatticeSpec& s);
/// Frame k of the lattice run (groups 1, 2 (wall -> grain), 3; grain resultants = 0; platens).
Frame lattice_frame(const LatticeSpec& s, int k);

}  // namespace tx::sample
