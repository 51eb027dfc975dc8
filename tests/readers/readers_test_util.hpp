#pragma once
#include <unistd.h>
// Shared helpers of the reader tests: fixture paths, temp files, Love-Weber sums.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/run.hpp"
#include "core/line_reader.hpp"

namespace tx::readers::test {

inline std::filesystem::path sample(const std::string& rel) {
  return std::filesystem::path(TX_SOURCE_DIR) / "sample_data" / "readers" / rel;
}
inline std::filesystem::path shared(const std::string& rel) { return std::filesystem::path(TX_SHARED_DIR) / rel; }

/// Whole (decompressed) text of a file.
inline std::string slurp(const std::filesystem::path& p) {
  LineReader r(p);
  std::string out;
  std::string_view l;
  while (r.next(l)) {
    out.append(l);
    out.push_back('\n');
  }
  return out;
}

/// A fresh temp directory for this test (per process: ctest -j runs tests side by side).
inline std::filesystem::path temp_dir(const std::string& name) {
  std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("tx_readers_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline std::filesystem::path write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

/// Lines of a text (without '\n').
inline std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> v;
  std::istringstream s(text);
  std::string l;
  while (std::getline(s, l)) v.push_back(l);
  return v;
}
inline std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& l : v) s += l + "\n";
  return s;
}

/// Internal Love-Weber sum of a pair group, sum_k f_k (x) b_k (tension positive, N m).
inline Eigen::Matrix3d pair_sum(const ForceSet& s) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (Eigen::Index k = 0; k < s.force.cols(); ++k) m += s.force.col(k) * s.branch.col(k).transpose();
  return m;
}
/// Particle-centred sum of a boundary group: sum_k f_k (x) (point_k - x_body).
inline Eigen::Matrix3d boundary_sum(const ForceSet& s, const GrainState& g) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (Eigen::Index k = 0; k < s.force.cols(); ++k) {
    Eigen::Vector3d r = s.point.col(k) - g.position.col(s.body[static_cast<std::size_t>(k)]);
    m += s.force.col(k) * r.transpose();
  }
  return m;
}
inline double rel_err(const Eigen::Matrix3d& a, const Eigen::Matrix3d& ref) {
  return (a - ref).cwiseAbs().maxCoeff() / ref.cwiseAbs().maxCoeff();
}
/// Net force on each grain from the grain-grain group (acting on body, reaction on other).
inline Eigen::Matrix3Xd pair_force_per_grain(const ForceSet& s, std::size_t n) {
  Eigen::Matrix3Xd f = Eigen::Matrix3Xd::Zero(3, static_cast<Eigen::Index>(n));
  for (Eigen::Index k = 0; k < s.force.cols(); ++k) {
    f.col(s.body[static_cast<std::size_t>(k)]) += s.force.col(k);
    f.col(s.other[static_cast<std::size_t>(k)]) -= s.force.col(k);
  }
  return f;
}

}  // namespace tx::readers::test
