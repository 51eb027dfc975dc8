#include "corrections/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <optional>

#include "core/error.hpp"
#include "core/run_io.hpp"

namespace tx::corrections {
namespace {

/// Builds the table row by row; columns are created on first use in a fixed order.
class RowWriter {
 public:
  explicit RowWriter(Table& t) : table_(t) {}
  void begin_row() { ++row_; }
  void put(const std::string& name, const std::string& unit, double value) {
    Column* c = table_.find(name);
    if (!c) {
      c = &table_.add(name, unit);
      c->values.assign(row_ - 1, NAN);
    }
    c->values.resize(row_ - 1, NAN);
    c->values.push_back(value);
  }
  void put_cyl(const std::string& name, const OptTensor& t) {
    put(name + "_ax", "Pa", t ? (*t)(2, 2) : NAN);
    put(name + "_rad", "Pa", t ? 0.5 * ((*t)(0, 0) + (*t)(1, 1)) : NAN);
  }
  void put_cyl(const std::string& name, const std::map<ForceGroup, Eigen::Matrix3d>& m, ForceGroup g) {
    auto it = m.find(g);
    put_cyl(name, it == m.end() ? OptTensor{} : OptTensor{it->second});
  }
  void put_closure(const std::string& name, const Closure& c) {
    put_cyl(name + "_left", c.left);
    put_cyl(name + "_right", c.right);
    put_cyl(name + "_res", c.residual);
    put(name + "_res_norm", "Pa", c.residual_norm);
    put(name + "_res_frac", "1", c.residual_fraction);
  }
  void put_invariants(const std::string& suffix, const Invariants& v) {
    put("sigma_ax" + suffix, "Pa", v.sigma_ax);
    put("sigma_rad" + suffix, "Pa", v.sigma_rad);
    put("q" + suffix, "Pa", v.q);
    put("p" + suffix, "Pa", v.p);
    put("q_over_p" + suffix, "1", v.q_over_p);
    put("phi" + suffix, "deg", v.phi * 180.0 / std::numbers::pi);
  }
  void end() {
    for (Column& c : table_.columns()) c.values.resize(row_, NAN);
  }

 private:
  Table& table_;
  std::size_t row_ = 0;
};

}  // namespace

std::string csv_safe(std::string s) {
  for (char& c : s) {
    if (c == ',')
      c = ';';
    else if (c == '[')
      c = '(';
    else if (c == ']')
      c = ')';
    else if (c == '\n' || c == '\r')
      c = ' ';
  }
  return s;
}

namespace {

/// What the frame loop of analyze_run_report collects besides the rows.
struct RunRecord {
  std::map<std::string, std::size_t> note_count;
  std::vector<std::string> note_order;
  std::vector<double> heights, volumes;
  std::vector<Stage> stages;
  // Where V and H come from, per frame (codes into the legends of the *_source columns).
  std::vector<std::string> volume_legend, height_legend;
  bool overridden_noted = false;
  std::optional<std::string> first_fold;
  void note(const std::string& s) {
    if (note_count[s]++ == 0) note_order.push_back(s);
  }
};

/// 1-based code of `text` in `legend` (appended if new).
double code_of(std::vector<std::string>& legend, const std::string& text) {
  auto it = std::find(legend.begin(), legend.end(), text);
  if (it == legend.end()) {
    legend.push_back(text);
    return static_cast<double>(legend.size());
  }
  return static_cast<double>(it - legend.begin() + 1);
}

/// The geometry of frame k, with the self-intersection check on the frames that get it.
FrameGeometry analysed_geometry(const Frame& frame, const RunMeta& meta, const AnalysisOptions& options, std::size_t k,
                                const std::string& where) {
  GeometryOptions gopt = options.geometry;
  const int every = options.self_intersection_every;
  gopt.check_self_intersection =
      gopt.check_self_intersection && (k == 0 || (every > 0 && k % static_cast<std::size_t>(every) == 0));
  // a fold is a state of a membrane without self-contact, not bad input: noted, analysed
  gopt.self_intersection_is_error = false;
  return frame_geometry(frame, meta, gopt, where);
}

/// The notes of one frame: folds, the volume and height definitions, the decomposition's own.
void note_frame(RunRecord& rec, const FrameGeometry& geo, const FrameDecomposition& d, const std::string& where,
                int every) {
  if (geo.self_intersects) {
    if (!rec.first_fold) rec.first_fold = where;
    rec.note(
        "membrane surface self-intersects (a fold; the membrane has no self-contact): the volume counts the "
        "folded part with its sign; first in " +
        *rec.first_fold + "; checked on the first and every " + std::to_string(every) + "th frame");
  }
  rec.note("volume: " + geo.volume_method + " (" + geo.volume_source + "); height: " + geo.height_method + " (" +
           geo.height_source + ")");
  if (std::isfinite(geo.source_volume) && geo.source_volume_method != geo.volume_method && !rec.overridden_noted) {
    rec.overridden_noted = true;
    char b[64];
    std::snprintf(b, sizeof b, "%+.3g %%", 100.0 * (geo.volume / geo.source_volume - 1.0));
    rec.note("volume: the given sample geometry overrides the source's own volume (" + geo.source_volume_method +
             "): " + b + " in the first frame where both exist");
  }
  for (const std::string& s : d.notes) rec.note(s);
  if (!d.transfer_reference.empty()) rec.note("transfer term l(2) from the " + d.transfer_reference);
}

/// The columns of one frame, in the table's order (corrections/analysis.hpp).
void put_row(RowWriter& w, RunRecord& rec, const Frame& frame, const FrameGeometry& geo, const FrameDecomposition& d,
             double p_run) {
  using G = ForceGroup;
  w.begin_row();
  w.put("step", "1", static_cast<double>(frame.step));
  w.put("time", "s", frame.time);
  w.put("stage", "1", static_cast<double>(static_cast<int>(frame.stage)));
  w.put("height", "m", geo.height);
  w.put("volume", "m3", geo.volume);
  w.put("a_end", "m2", geo.a_end);
  w.put("radius_mid", "m", geo.radius_mid);
  w.put("radius_eq", "m", geo.radius_equivalent());
  w.put("lateral_area", "m2", geo.lateral_area);
  w.put("volume_source", "", code_of(rec.volume_legend, geo.volume_method + ": " + geo.volume_source));
  w.put("height_source", "", code_of(rec.height_legend, geo.height_method + ": " + geo.height_source));
  w.put("confining_pressure", "Pa", p_run > 0 ? p_run : NAN);
  w.put("eps_a", "1", NAN);  // filled once the reference frame is known
  w.put("eps_v", "1", NAN);
  w.put("eps_r", "1", NAN);
  w.put_cyl("sigma_g1", d.boundary, G::platen_grain);
  w.put_cyl("sigma_g1_rterm", d.boundary_r_term, G::platen_grain);
  w.put_cyl("sigma_g2", d.boundary, G::membrane_grain);
  w.put_cyl("sigma_g2_rterm", d.boundary_r_term, G::membrane_grain);
  w.put_cyl("sigma_g3", d.internal, G::grain_grain);
  w.put_cyl("sigma_g4", d.boundary, G::oring);
  w.put_cyl("sigma_g5", d.boundary, G::fluid_membrane);
  w.put_cyl("sigma_g6", d.internal, G::membrane_internal);
  w.put_cyl("sigma_res_p", d.grain_resultant);
  w.put_cyl("sigma_res_m", d.membrane_resultant);
  w.put_closure("eq4", d.eq4);
  w.put_closure("eq5", d.eq5);
  w.put_closure("eq6", d.eq6);
  for (const auto& [name, c] : {std::pair<const char*, const Closure*>{"eq4_static", &d.eq4_static},
                                {"eq5_static", &d.eq5_static},
                                {"eq6_static", &d.eq6_static}}) {
    w.put_cyl(std::string(name) + "_res", c->residual);
    w.put(std::string(name) + "_res_norm", "Pa", c->residual_norm);
    w.put(std::string(name) + "_res_frac", "1", c->residual_fraction);
  }
  w.put_cyl("mem_oring", d.mem_oring);
  w.put_cyl("mem_internal", d.mem_internal);
  w.put_cyl("mem_transfer", d.mem_transfer);
  w.put_cyl("mem_unbalanced", d.mem_unbalanced);
  w.put("app_zz_closed", "Pa", d.applied_zz_closed_form);
  w.put("app_rad_over_p", "1", d.applied_rad_over_p);
  static const char* const comp[6] = {"xx", "yy", "zz", "xy", "xz", "yz"};
  static const int ij[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
  for (int c = 0; c < 6; ++c)
    w.put(std::string("sigma_int_") + comp[c], "Pa",
          d.sigma_internal ? 0.5 * ((*d.sigma_internal)(ij[c][0], ij[c][1]) + (*d.sigma_internal)(ij[c][1], ij[c][0]))
                           : NAN);
  static const char* const comp9[9] = {"xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"};
  for (int c = 0; c < 9; ++c)
    w.put(std::string("sigma_lw_") + comp9[c], "Pa", d.sigma_lw ? (*d.sigma_lw)(c / 3, c % 3) : NAN);
  w.put_invariants("_int", d.internal_inv);
  w.put_invariants("_meas", d.measured_inv);
  w.put("delta_q", "Pa", d.delta_q);
  w.put("delta_p", "Pa", d.delta_p);
}

/// eps_a, eps_v, eps_r of the k frames against the reference state of `options`.
void put_strains(Table& table, const RunRecord& rec, const RunMeta& meta, const AnalysisOptions& options,
                 std::size_t k) {
  double h0 = NAN, v0 = NAN;
  std::size_t ref = 0;
  if (options.strain_reference == StrainReference::first_shear_frame) {
    for (std::size_t i = 0; i < k; ++i)
      if (rec.stages[i] == Stage::shear) {
        ref = i;
        break;
      }
  }
  if (options.strain_reference == StrainReference::run_meta) {
    if (!(meta.initial_height > 0) || !(meta.initial_diameter > 0))
      throw InputError(options.source_name,
                       "strain reference run_meta: initial_height and initial_diameter must be > 0");
    h0 = meta.initial_height;
    v0 = std::numbers::pi * 0.25 * meta.initial_diameter * meta.initial_diameter * h0;
  } else {
    h0 = rec.heights[ref];
    v0 = rec.volumes[ref];
  }
  const double r0 = std::sqrt(v0 / (std::numbers::pi * h0));
  Column* ea = table.find("eps_a");
  Column* ev = table.find("eps_v");
  Column* er = table.find("eps_r");
  for (std::size_t i = 0; i < k; ++i) {
    ea->values[i] = 1.0 - rec.heights[i] / h0;
    ev->values[i] = 1.0 - rec.volumes[i] / v0;
    er->values[i] = 1.0 - std::sqrt(rec.volumes[i] / (std::numbers::pi * rec.heights[i])) / r0;
  }
}

/// The notes with their frame counts, the legends of the *_source columns and the summary lines.
void finish_report(AnalysisReport& report, const RunRecord& rec, double p_run, const std::string& p_source,
                   std::size_t k) {
  for (const std::string& s : rec.note_order)
    report.notes.push_back(s + " (" + std::to_string(rec.note_count.at(s)) + " of " + std::to_string(k) + " frames)");
  // The sources, in the header of their columns ("1 = ...; 2 = ..."), so the CSV alone says.
  auto legend = [](const std::vector<std::string>& l) {
    std::string u;
    for (std::size_t i = 0; i < l.size(); ++i) u += (i ? "; " : "") + std::to_string(i + 1) + " = " + l[i];
    return csv_safe(u);
  };
  if (Column* c = report.table.find("volume_source")) c->unit = legend(rec.volume_legend);
  if (Column* c = report.table.find("height_source")) c->unit = legend(rec.height_legend);
  for (const std::string& v : rec.volume_legend) report.volume_sources.push_back(v);
  for (const std::string& h : rec.height_legend) report.height_sources.push_back(h);
  char pb[96];
  std::snprintf(pb, sizeof pb, "%.6g kPa", p_run / 1e3);
  report.pressure_source = p_run > 0 ? std::string(pb) + " (" + p_source + ")"
                                     : "unknown (the source does not carry it and --confining-pressure was not given): "
                                       "the columns that need it are empty";
  if (Column* c = report.table.find("confining_pressure")) c->unit = csv_safe("Pa; " + report.pressure_source);
}

}  // namespace

AnalysisReport analyze_run_report(FrameSource& source, const AnalysisOptions& options) {
  AnalysisReport report;
  RowWriter w(report.table);
  const RunMeta& meta = source.meta();
  RunRecord rec;
  const double p_run = meta.confining_pressure;
  std::string p_source = "run metadata";
  if (auto it = meta.provenance.find("confining_pressure_source"); it != meta.provenance.end()) p_source = it->second;
  std::size_t k = 0;
  while (std::optional<Frame> frame = source.next()) {
    const std::string where = (options.source_name.empty() ? std::string() : options.source_name + ": ") + "frame " +
                              std::to_string(k) + " (step " + std::to_string(frame->step) + ")";
    const FrameGeometry geo = analysed_geometry(*frame, meta, options, k, where);
    const FrameDecomposition d = decompose_frame(*frame, meta, geo, options.decomposition);
    note_frame(rec, geo, d, where, options.self_intersection_every);
    rec.heights.push_back(geo.height);
    rec.volumes.push_back(geo.volume);
    rec.stages.push_back(frame->stage);
    put_row(w, rec, *frame, geo, d, p_run);
    ++k;
  }
  w.end();
  if (k == 0)
    throw InputError(options.source_name,
                     "no complete frame: nothing to analyse (a run interrupted before its first frame?)");
  put_strains(report.table, rec, meta, options, k);
  finish_report(report, rec, p_run, p_source, k);
  return report;
}

Table analyze_run(FrameSource& source, const AnalysisOptions& options) {
  return analyze_run_report(source, options).table;
}

void write_analysis(const Table& table, const std::filesystem::path& csv_path, const std::filesystem::path& run_path,
                    const std::string& name) {
  if (!csv_path.empty()) table.write_csv(csv_path);
  if (!run_path.empty()) write_analysis_table(run_path, name, table);
}

}  // namespace tx::corrections
