#include "cli/figure.hpp"

#include <gnuplot-iostream.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace tx::cli {

std::string gp_quote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

namespace {

/// First CSV column (1-based) of each series: x, y and, for a band, y_high.
std::vector<std::size_t> first_columns(const Figure& fig) {
  std::vector<std::size_t> c;
  std::size_t next = 1;
  for (const Series& s : fig.series) {
    c.push_back(next);
    next += s.style == "band" ? 3 : 2;
  }
  return c;
}

void write_csv(const Figure& fig, const std::filesystem::path& p) {
  std::ofstream o(p);
  if (!o) throw InputError(p.string(), "cannot open for writing");
  std::size_t rows = 0;
  for (std::size_t k = 0; k < fig.series.size(); ++k) {
    const Series& s = fig.series[k];
    const std::string label = s.label.empty() ? "series " + std::to_string(k + 1) : s.label;
    o << (k ? "," : "") << '"' << label << " (x)\",\"" << label << (s.style == "band" ? " (low)\",\"" : " (y)\"");
    if (s.style == "band") o << label << " (high)\"";
    rows = std::max(rows, s.x.size());
  }
  o << "\n";
  char buf[40];
  auto put = [&](double v) {
    if (std::isnan(v)) return;
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    o.write(buf, r.ptr - buf);
  };
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t k = 0; k < fig.series.size(); ++k) {
      const Series& s = fig.series[k];
      if (k) o << ',';
      if (r < s.x.size()) put(s.x[r]);
      o << ',';
      if (r < s.y.size()) put(s.y[r]);
      if (s.style == "band") {
        o << ',';
        if (r < s.y_high.size()) put(s.y_high[r]);
      }
    }
    o << "\n";
  }
}

/// The plot command of one panel (series with that panel number), or "" if it has none.
std::string plot_lines(const Figure& fig, const std::string& csv, int panel) {
  const std::vector<std::size_t> col = first_columns(fig);
  std::ostringstream s;
  bool any = false;
  for (std::size_t k = 0; k < fig.series.size(); ++k) {
    const Series& sr = fig.series[k];
    if (sr.panel != panel) continue;
    s << (any ? ", \\\n     " : "plot ") << gp_quote(csv) << " using " << col[k] << ":" << col[k] + 1;
    any = true;
    const std::string colour = sr.color.empty() ? "" : " linecolor rgb " + gp_quote(sr.color);
    if (sr.style == "band") {
      s << ":" << col[k] + 2 << " with filledcurves" << (sr.color.empty() ? "" : " fillcolor rgb " + gp_quote(sr.color))
        << " fillstyle transparent solid 0.18 noborder";
    } else {
      std::string style = sr.style;
      if (style == "dashed") style = "lines dashtype 2";
      if (style == "dotted") style = "lines dashtype 3";
      char w[32];
      std::snprintf(w, sizeof w, "%g", sr.width);
      s << " with " << style << " linewidth " << w << colour;
    }
    s << (sr.right_axis ? " axes x1y2" : "") << (sr.label.empty() ? " notitle" : " title " + gp_quote(sr.label));
  }
  return any ? s.str() + "\n" : "";
}

/// Settings and plot commands for one terminal: a single panel, or the two panels of a
/// figure with lower_ylabel in a multiplot (x range shared, legends on the right).
std::string body_of(const Figure& fig, const std::string& csv, bool has_y2) {
  std::ostringstream b;
  b << "set title " << gp_quote(fig.title) << "\n";
  if (fig.lower_ylabel.empty()) {
    b << "set xlabel " << gp_quote(fig.xlabel) << " offset 0,0.6\nset ylabel " << gp_quote(fig.ylabel) << "\n"
      << "set key " << fig.key_position << (fig.key_position == "below" ? " nobox" : " box opaque")
      << "\nset grid\nset tics nomirror\nset border 3\nset lmargin 12\n";
    if (has_y2) b << "set y2label " << gp_quote(fig.y2label) << "\nset y2tics\nset border 11\nset rmargin 12\n";
    b << plot_lines(fig, csv, 0);
    return b.str();
  }
  double lo = INFINITY, hi = -INFINITY;
  for (const Series& s : fig.series)
    for (double v : s.x)
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
  if (lo < hi) b << "set xrange [" << lo << ":" << hi << "]\n";
  // Legends beside each panel, anchored at the same x (an "outside" key is justified by its width).
  b << "set grid\nset tics nomirror\nset border 3\nset key at screen 0.62,0.93 left top vertical Left reverse nobox\n"
    << "set multiplot\nset lmargin at screen 0.08\nset rmargin at screen 0.60\n"
    << "set tmargin at screen 0.93\nset bmargin at screen 0.42\nset format x ''\nunset xlabel\n"
    << "set ylabel " << gp_quote(fig.ylabel) << "\n"
    << plot_lines(fig, csv, 0)
    << "unset title\nset format x '%g'\nset tmargin at screen 0.36\nset bmargin at screen 0.08\n"
    << "set xlabel " << gp_quote(fig.xlabel) << " offset 0,0.6\nset ylabel " << gp_quote(fig.lower_ylabel) << "\n"
    << "set key at screen 0.62,0.36 left top vertical Left reverse nobox\nset xzeroaxis linetype -1 linewidth 1\n"
    << plot_lines(fig, csv, 1) << "unset multiplot\n";
  return b.str();
}

}  // namespace

std::filesystem::path render(const Figure& fig, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const std::filesystem::path csv = dir / (fig.name + ".csv"), gp = dir / (fig.name + ".gp"),
                              png = dir / (fig.name + ".png"), svg = dir / (fig.name + ".svg");
  write_csv(fig, csv);
  bool has_y2 = false;
  for (const auto& s : fig.series) has_y2 = has_y2 || s.right_axis;
  const std::string header = "set datafile separator comma\nset datafile missing ''\nset key autotitle columnhead\n";
  const std::string body = body_of(fig, csv.filename().string(), has_y2);
  const bool two = !fig.lower_ylabel.empty();
  const std::string size = two ? "1400,1000" : "1000,760";
  std::ostringstream script;
  script << "# " << fig.title << "\n# data: " << csv.filename().string() << "\n"
         << header << "set terminal pngcairo noenhanced size " << size << " font 'DejaVu Sans,12'\nset output "
         << gp_quote(png.filename().string()) << "\n"
         << body << "set terminal svg noenhanced size " << size << " dynamic font 'DejaVu Sans,12'\nset output "
         << gp_quote(svg.filename().string())
         << "\n"
         // a multiplot cannot be replotted: draw it again
         << (two ? body : "replot\n") << "unset output\n";
  {
    std::ofstream o(gp);
    if (!o) throw InputError(gp.string(), "cannot open for writing");
    o << script.str();
  }
  {
    // gnuplot runs in the figure's folder so the script's relative paths resolve.
    const std::filesystem::path adir = std::filesystem::absolute(dir);
    Gnuplot g("cd " + gp_quote(adir.string()) + " && gnuplot 2>" +
              gp_quote((adir / (fig.name + ".gnuplot.log")).string()));
    g << "load " << gp_quote(gp.filename().string()) << "\n";
    g.flush();
  }  // closing the pipe waits for gnuplot
  std::error_code ec;
  if (!std::filesystem::exists(png) || std::filesystem::file_size(png, ec) == 0)
    throw InputError(png.string(), "gnuplot did not write the figure (see " + fig.name + ".gnuplot.log)");
  const auto log = dir / (fig.name + ".gnuplot.log");
  if (std::filesystem::exists(log) && std::filesystem::file_size(log, ec) == 0) std::filesystem::remove(log);
  return png;
}

}  // namespace tx::cli
