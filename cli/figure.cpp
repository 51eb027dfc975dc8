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

void write_csv(const Figure& fig, const std::filesystem::path& p) {
  std::ofstream o(p);
  if (!o) throw InputError(p.string(), "cannot open for writing");
  std::size_t rows = 0;
  for (std::size_t k = 0; k < fig.series.size(); ++k) {
    const Series& s = fig.series[k];
    o << (k ? "," : "") << '"' << s.label << " (x)\",\"" << s.label << " (y)\"";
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
    }
    o << "\n";
  }
}

std::string plot_lines(const Figure& fig, const std::string& csv) {
  std::ostringstream s;
  s << "plot ";
  for (std::size_t k = 0; k < fig.series.size(); ++k) {
    const Series& sr = fig.series[k];
    std::string style = sr.style == "dashed" ? "lines dashtype 2" : sr.style;
    s << (k ? ", \\\n     " : "") << gp_quote(csv) << " using " << 2 * k + 1 << ":" << 2 * k + 2 << " with " << style
      << " linewidth 2" << (sr.right_axis ? " axes x1y2" : "") << " title " << gp_quote(sr.label);
  }
  return s.str() + "\n";
}

}  // namespace

std::filesystem::path render(const Figure& fig, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const std::filesystem::path csv = dir / (fig.name + ".csv"), gp = dir / (fig.name + ".gp"),
                              png = dir / (fig.name + ".png"), svg = dir / (fig.name + ".svg");
  write_csv(fig, csv);
  bool has_y2 = false;
  for (const auto& s : fig.series) has_y2 = has_y2 || s.right_axis;
  std::ostringstream body;
  body << "set datafile separator comma\nset datafile missing ''\nset key autotitle columnhead\n"

       << "set title " << gp_quote(fig.title) << "\n"
       << "set xlabel " << gp_quote(fig.xlabel) << " offset 0,0.6\nset ylabel " << gp_quote(fig.ylabel) << "\n"
       << "set key " << fig.key_position << (fig.key_position == "below" ? " nobox" : " box opaque") << "\nset grid\nset tics nomirror\n"
       << "set border 3\nset lmargin 12\n";
  if (has_y2) body << "set y2label " << gp_quote(fig.y2label) << "\nset y2tics\nset border 11\nset rmargin 12\n";
  // Data lines start on row 2 (row 1 is the header): skip it explicitly for older gnuplots.
  const std::string plot = plot_lines(fig, csv.filename().string());
  std::ostringstream script;
  script << "# " << fig.title << "\n# data: " << csv.filename().string() << "\n" << body.str()
         << "set terminal pngcairo noenhanced size 1000,760 font 'DejaVu Sans,12'\nset output "
         << gp_quote(png.filename().string()) << "\n"
         << plot << "set terminal svg noenhanced size 1000,760 dynamic font 'DejaVu Sans,12'\nset output "
         << gp_quote(svg.filename().string()) << "\n"
         << "replot\nunset output\n";
  {
    std::ofstream o(gp);
    if (!o) throw InputError(gp.string(), "cannot open for writing");
    o << script.str();
  }
  {
    // gnuplot runs in the figure's folder so the script's relative paths resolve.
    const std::filesystem::path adir = std::filesystem::absolute(dir);
    Gnuplot g("cd " + gp_quote(adir.string()) + " && gnuplot 2>" + gp_quote((adir / (fig.name + ".gnuplot.log")).string()));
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
