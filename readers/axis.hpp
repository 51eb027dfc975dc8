#pragma once
/// \file Rotation that brings a source's sample axis onto z (a cyclic permutation of the
/// coordinates, a proper rotation): axis y -> (x,y,z)_new = (z,x,y)_old; axis x -> (y,z,x)_old.
#include <Eigen/Core>
#include <string>
#include <string_view>

#include "core/error.hpp"

namespace tx::readers {

class AxisPermutation {
 public:
  AxisPermutation() = default;
  /// \param axis "x", "y", "z" or "" (= z); anything else throws InputError.
  explicit AxisPermutation(std::string_view axis, const std::string& location = "axial_axis") {
    if (axis.empty() || axis == "z")
      shift_ = 0;
    else if (axis == "y")
      shift_ = 1;
    else if (axis == "x")
      shift_ = 2;
    else
      throw InputError(location, "expected x, y or z, got '" + std::string(axis) + "'");
  }
  /// new component k = old component src(k).
  int src(int k) const { return (k + 2 * shift_) % 3; }
  bool identity() const { return shift_ == 0; }
  /// The old axis that becomes z.
  char axis_name() const { return "zyx"[shift_]; }
  /// Applies the permutation in place to every column of m (3 x N).
  void apply(Eigen::Matrix3Xd& m) const {
    if (shift_ == 0) return;
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      Eigen::Vector3d v = m.col(c);
      for (int k = 0; k < 3; ++k) m(k, c) = v(src(k));
    }
  }

 private:
  int shift_ = 0;
};

}  // namespace tx::readers
