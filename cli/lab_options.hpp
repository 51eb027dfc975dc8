#pragma once
/// \file Command-line description of a lab test file (CSV with a column mapping, or GDSLAB).
#include <string>
#include <vector>

#include "cli/options.hpp"
#include "lab/lab_data.hpp"

namespace tx::cli {

struct LabArgs {
  std::vector<std::string> files;  ///< --lab, repeatable
  std::string axial, load, volume, cell, cell_column, pore_column, height, diameter;
  std::string axial_kind = "displacement", load_kind = "force", volume_sign = "contraction";
  std::string delimiter = ",";
  bool no_header = false;
  int gds_stage = -1;
};

void add_lab_options(po::options_description& opts, LabArgs& a);
/// Reads the lab test: GDSLAB exports are recognised by their "Start of Repeated Data" line,
/// anything else needs the column mapping (--axial, --load, ...). Contradictory options
/// (--cell with --cell-column, or with a GDSLAB export that records its cell pressure) are
/// refused, naming both. \throws InputError unless exactly one --lab is given.
corrections::LabTest read_lab(const LabArgs& a);
/// Every --lab file with the same mapping; --cell is one pressure for all of them or a
/// comma-separated list of one per file, in order.
std::vector<corrections::LabTest> read_labs(const LabArgs& a);

}  // namespace tx::cli
