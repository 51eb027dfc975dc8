#pragma once
/// \file What the CLI tests (tests/cli/*_test.cpp, one executable) share: the sample data, a
/// scratch folder per test, the lab file's mapping, a figure's CSV.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <fstream>
#include <regex>
#include <sstream>

#include "cli/commands.hpp"
#include "tests/support/process.hpp"
#include "core/error.hpp"
#include "core/run_io.hpp"
#include "core/table.hpp"
#include "corrections/analysis.hpp"
#include "lab/formulas.hpp"
#include "lab/lab_dem.hpp"

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

namespace tx::cli {

inline const fs::path kSource = TX_SOURCE_DIR;
inline const fs::path kSampleRun = kSource / "sample_data/sample_run.h5";
using test::Result;
using test::run_cli;
inline fs::path temp_dir(const std::string& name) { return test::temp_dir("tx_cli_", name); }
inline std::string read_file(const fs::path& p) { return test::slurp(p); }

/// A figure's CSV: quoted labels, one x/y (x/low/high for a band) column per series; empty
/// fields (shorter series, absent values) are skipped.
inline std::vector<std::pair<std::string, std::vector<double>>> figure_csv(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  std::vector<std::pair<std::string, std::vector<double>>> cols;
  for (std::size_t a = line.find('"'); a != std::string::npos; a = line.find('"', line.find('"', a + 1) + 1))
    cols.push_back({line.substr(a + 1, line.find('"', a + 1) - a - 1), {}});
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    for (std::size_t k = 0; std::getline(ss, cell, ','); ++k)
      if (!cell.empty() && k < cols.size()) cols[k].second.push_back(std::stod(cell));
  }
  return cols;
}

/// The mapping of sample_data/lab/CD_100kPa.csv (no header; mm, kN, cm3).
inline const std::string kLabArgs =
    "--lab " + (kSource / "sample_data/lab/CD_100kPa.csv").string() +
    " --no-header --axial 1:mm --load 2:kN --volume 3:cm3 --volume-sign expansion --cell "
    "100kPa --height 200mm --diameter 100mm";

}  // namespace tx::cli
