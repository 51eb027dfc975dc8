#pragma once
/// \file A figure = named series on one or two y axes, optionally with a second panel below
/// sharing the x axis (e.g. differences). render() writes, side by side, `<name>.csv` (the
/// data, one x/y column pair per series, x/y/y_high for a band), `<name>.gp` (the gnuplot
/// script, reading that CSV, so the figure can be re-made or restyled by hand), `<name>.png`
/// (pngcairo) and `<name>.svg`, by piping the script through gnuplot-iostream.
#include <filesystem>
#include <string>
#include <vector>

namespace tx::cli {

struct Series {
  std::string label;         ///< legend entry; empty = no entry (e.g. the second of two markers)
  std::vector<double> x, y;  ///< NaN entries are skipped (absent values)
  bool right_axis = false;   ///< plot against the y2 axis
  /// gnuplot style: "lines", "points", "linespoints", "dashed", "dotted", or "band" (the area
  /// between y and y_high filled, translucent)
  std::string style = "lines";
  std::vector<double> y_high = {};  ///< upper edge of a "band"
  std::string color = {};           ///< gnuplot colour ("#1f77b4"); empty = gnuplot's sequence
  int panel = 0;                    ///< 0 = main panel, 1 = the panel below (Figure::lower_ylabel)
  double width = 2;                 ///< line width
};

struct Figure {
  std::string name;   ///< file stem, e.g. "fig08_stress_strain"
  std::string title;  ///< includes the run name
  std::string xlabel, ylabel, y2label;
  std::vector<Series> series;
  std::string key_position = "below";  ///< gnuplot "set key" position (below the plot: never over the data)
  /// Non-empty: a second panel below the main one, with this y label, for the series with
  /// panel = 1; both panels share the x range, and each has its legend on its right.
  std::string lower_ylabel = {};
};

/// Writes the four files into `dir`; returns the PNG path. Throws InputError if gnuplot fails.
std::filesystem::path render(const Figure& fig, const std::filesystem::path& dir);

/// Escapes a label for a gnuplot double-quoted string (underscores are literal: noenhanced).
std::string gp_quote(const std::string& s);

}  // namespace tx::cli
