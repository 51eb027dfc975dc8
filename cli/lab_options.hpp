#pragma once
/// \file Command-line description of a lab test file (CSV with a column mapping, or GDSLAB).
#include <string>

#include "cli/options.hpp"
#include "corrections/lab_data.hpp"

namespace tx::cli {

struct LabArgs {
  std::string file, axial, load, volume, cell, cell_column, pore_column, height, diameter;
  std::string axial_kind = "displacement", load_kind = "force", volume_sign = "contraction";
  std::string delimiter = ",";
  bool no_header = false;
  int gds_stage = -1;
};

void add_lab_options(po::options_description& opts, LabArgs& a);
/// Reads the lab test: GDSLAB exports are recognised by their "Start of Repeated Data" line,
/// anything else needs the column mapping (--axial, --load, ...).
corrections::LabTest read_lab(const LabArgs& a);

}  // namespace tx::cli
