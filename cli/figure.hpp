#pragma once
/// \file A figure = named series on one or two y axes. render() writes, side by side,
/// `<name>.csv` (the data, one x/y column pair per series), `<name>.gp` (the gnuplot script,
/// reading that CSV, so the figure can be re-made or restyled by hand), `<name>.png`
/// (pngcairo) and `<name>.svg`, by piping the script through gnuplot-iostream.
#include <filesystem>
#include <string>
#include <vector>

namespace tx::cli {

struct Series {
  std::string label;
  std::vector<double> x, y;  ///< NaN entries are skipped (absent values)
  bool right_axis = false;   ///< plot against the y2 axis
  std::string style = "lines";  ///< gnuplot style: "lines", "points", "linespoints", "dashed"
};

struct Figure {
  std::string name;     ///< file stem, e.g. "fig08_stress_strain"
  std::string title;    ///< includes the run name
  std::string xlabel, ylabel, y2label;
  std::vector<Series> series;
  std::string key_position = "below";  ///< gnuplot "set key" position (below the plot: never over the data)
};

/// Writes the four files into `dir`; returns the PNG path. Throws InputError if gnuplot fails.
std::filesystem::path render(const Figure& fig, const std::filesystem::path& dir);

/// Escapes a label for a gnuplot double-quoted string (underscores are literal: noenhanced).
std::string gp_quote(const std::string& s);

}  // namespace tx::cli
