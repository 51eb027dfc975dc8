// The HDF5 run writer (schema v1, docs/run-format.md) and copy_frames (core/frame_sink.hpp).
//
// Crash safety: frames go to "<path>.partial"; each frame's group gets its `complete`
// attribute last, then the file is flushed. The default (earliest) file format is used on
// purpose: it has no superblock status flags, so a file left by a killed writer opens again
// without h5clear, and objects written after the last flush lie beyond the flushed EOA,
// where they cannot damage what was flushed.
#include <cmath>
#include <system_error>

#include "core/frame_sink.hpp"
#include "core/hdf5_io.hpp"
#include "core/run_io.hpp"

namespace tx {
namespace {

using namespace h5io;

template <int R>
void write_imat(hid_t g, const Where& w, const std::string& name,
                const Eigen::Matrix<std::int64_t, R, Eigen::Dynamic>& m, int deflate) {
  write_raw(g, w, name, H5T_NATIVE_INT64, H5T_STD_I64LE, m.data(), static_cast<hsize_t>(m.cols()), R, deflate);
}

void write_meta(hid_t file, const std::string& fname, const RunMeta& m) {
  const Where root{fname, "/"};
  attr_str(file, root, "format", "triaxkit-run");
  attr_i64(file, root, "schema_version", RunMeta::kSchemaVersion);
  const Where wm = root.sub("meta");
  Hid g = create_group(file, wm);
  attr_str(g.get(), wm, "name", m.name);
  attr_str(g.get(), wm, "producer", m.producer);
  attr_str(g.get(), wm, "producer_version", m.producer_version);
  attr_str(g.get(), wm, "lateral_boundary", m.lateral_boundary);
  attr_str(g.get(), wm, "sign_convention", "compression positive (reported stresses); forces as acting on `body`");
  attr_str(g.get(), wm, "units", "SI (m, kg, s, N, Pa)");
  attr_f64(g.get(), wm, "initial_height", m.initial_height);
  attr_f64(g.get(), wm, "initial_diameter", m.initial_diameter);
  attr_f64(g.get(), wm, "confining_pressure", m.confining_pressure);
  attr_f64(g.get(), wm, "timestep", m.timestep);
  write_string_dataset(g.get(), wm, "scene_text", m.scene_text);
  if (m.membrane) {
    const Where w = wm.sub("membrane");
    Hid mg = create_group(g.get(), w);
    attr_str(mg.get(), w, "model", m.membrane->model);
    attr_f64(mg.get(), w, "youngs_modulus", m.membrane->youngs_modulus);
    attr_f64(mg.get(), w, "poisson_ratio", m.membrane->poisson_ratio);
    attr_f64(mg.get(), w, "thickness", m.membrane->thickness);
  }
  if (m.gravity) {
    Eigen::VectorXd gv = *m.gravity;
    write_vec(g.get(), wm, "gravity", gv, 0);
  }
  const Where wp = wm.sub("provenance");
  Hid pg = create_group(g.get(), wp);
  for (const auto& [k, v] : m.provenance) attr_str(pg.get(), wp, k.c_str(), v);
}

void write_frame(hid_t frames, const Where& wf, std::size_t k, const Frame& f, int z) {
  const Where w = wf.sub(std::to_string(k));
  Hid g = create_group(frames, w);
  attr_i64(g.get(), w, "step", f.step);
  attr_f64(g.get(), w, "time", f.time);
  attr_i64(g.get(), w, "stage", static_cast<std::int64_t>(f.stage));
  {
    const Where wg = w.sub("grains");
    Hid gg = create_group(g.get(), wg);
    write_m3(gg.get(), wg, "position", f.grains.position, z);
    if (f.grains.velocity.cols()) write_m3(gg.get(), wg, "velocity", f.grains.velocity, z);
    if (f.grains.angular_velocity.cols()) write_m3(gg.get(), wg, "angular_velocity", f.grains.angular_velocity, z);
    write_vec(gg.get(), wg, "radius", f.grains.radius, z);
    if (f.grains.mass.size()) write_vec(gg.get(), wg, "mass", f.grains.mass, z);
    if (!f.grains.id.empty()) write_idx(gg.get(), wg, "id", f.grains.id, z);
    if (f.grain_resultant) write_m3(gg.get(), wg, "resultant", *f.grain_resultant, z);
  }
  if (!f.groups.empty()) {
    const Where wg = w.sub("groups");
    Hid gg = create_group(g.get(), wg);
    for (const auto& [grp, fs] : f.groups) {
      const Where ws = wg.sub(std::string(group_name(grp)));
      Hid sg = create_group(gg.get(), ws);
      attr_i64(sg.get(), ws, "paper_group", static_cast<std::int64_t>(grp));
      write_m3(sg.get(), ws, "force", fs.force, z);
      write_m3(sg.get(), ws, "point", fs.point, z);
      if (fs.branch.cols()) write_m3(sg.get(), ws, "branch", fs.branch, z);
      write_idx(sg.get(), ws, "body", fs.body, z);
      write_idx(sg.get(), ws, "other", fs.other, z);
    }
  }
  if (f.membrane) {
    const MembraneState& ms = *f.membrane;
    const Where wm = w.sub("membrane");
    Hid mg = create_group(g.get(), wm);
    attr_str(mg.get(), wm, "kind", std::string(membrane_kind_name(ms.kind)));
    write_m3(mg.get(), wm, "node_position", ms.node_position, z);
    if (ms.node_velocity.cols()) write_m3(mg.get(), wm, "node_velocity", ms.node_velocity, z);
    if (ms.node_mass.size()) write_vec(mg.get(), wm, "node_mass", ms.node_mass, z);
    if (ms.node_radius.size()) write_vec(mg.get(), wm, "node_radius", ms.node_radius, z);
    if (!ms.node_ring.empty())
      write_raw(mg.get(), wm, "node_ring", H5T_NATIVE_INT8, H5T_STD_I8LE, ms.node_ring.data(), ms.node_ring.size(), 0,
                z);
    if (ms.facets.cols()) write_imat<3>(mg.get(), wm, "facets", ms.facets, z);
    if (ms.bonds.cols()) write_imat<2>(mg.get(), wm, "bonds", ms.bonds, z);
    if (f.membrane_resultant) write_m3(mg.get(), wm, "resultant", *f.membrane_resultant, z);
  }
  if (f.platens) {
    const PlatenState& p = *f.platens;
    const Where wp = w.sub("platens");
    Hid pg = create_group(g.get(), wp);
    Eigen::VectorXd zz(2), vv(2);
    zz << p.bottom_z, p.top_z;
    vv << p.bottom_velocity, p.top_velocity;
    Matrix3X ff(3, 2);
    ff.col(0) = p.bottom_force;
    ff.col(1) = p.top_force;
    write_vec(pg.get(), wp, "z", zz, 0);
    write_vec(pg.get(), wp, "velocity", vv, 0);
    write_m3(pg.get(), wp, "force", ff, 0);
  }
  if (f.energy) {
    const Where we = w.sub("energy");
    Hid eg = create_group(g.get(), we);
    attr_f64(eg.get(), we, "boundary_work", f.energy->boundary_work);
    attr_f64(eg.get(), we, "elastic", f.energy->elastic);
    attr_f64(eg.get(), we, "kinetic", f.energy->kinetic);
    attr_f64(eg.get(), we, "dissipated", f.energy->dissipated);
  }
  if (!f.scalars.empty()) {
    const Where ws = w.sub("scalars");
    Hid sg = create_group(g.get(), ws);
    for (const auto& [name, v] : f.scalars) attr_f64(sg.get(), ws, name.c_str(), v);
  }
  if (!f.restart.empty() || !f.restart_attributes.empty()) {
    const Where wr = w.sub("restart");
    Hid rg = create_group(g.get(), wr);
    for (const auto& [name, m] : f.restart)
      write_raw(rg.get(), wr, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, m.data(), static_cast<hsize_t>(m.cols()),
                static_cast<hsize_t>(m.rows()), z);
    for (const auto& [name, v] : f.restart_attributes) attr_f64(rg.get(), wr, name.c_str(), v);
  }
  // Written last: a frame without it is incomplete and is skipped by readers.
  attr_i64(g.get(), w, "complete", 1);
}

}  // namespace

// ---- RunWriter -------------------------------------------------------------------------

struct RunWriter::Impl {
  std::filesystem::path final_path, partial;
  RunWriterOptions opts;
  Hid file, frames;
  std::size_t count = 0;
  bool finished = false;
};

RunWriter::RunWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

RunWriter::RunWriter(const std::filesystem::path& path, RunWriterOptions opts) : impl_(std::make_unique<Impl>()) {
  quiet_hdf5();
  impl_->final_path = path;
  impl_->partial = partial_of(path);
  impl_->opts = opts;
  if (std::filesystem::exists(path) && !opts.overwrite)
    throw InputError(path.string(), "output exists; choose another name or allow overwriting (--overwrite)");
  if (std::filesystem::exists(impl_->partial)) {
    if (!opts.resumable && opts.overwrite) {
      std::error_code ec;
      std::filesystem::remove(impl_->partial, ec);
      if (ec) throw InputError(impl_->partial.string(), "cannot replace the leftover: " + ec.message());
    } else if (!opts.resumable) {
      throw InputError(impl_->partial.string(),
                       "exists (left by an interrupted run): delete it, or replace it with --overwrite");
    } else {
      throw InputError(impl_->partial.string(),
                       "exists (an interrupted run?): continue it with --resume, or delete it to start over");
    }
  }
}

RunWriter::RunWriter(const std::filesystem::path& path, const RunMeta& meta, RunWriterOptions opts)
    : RunWriter(path, opts) {
  begin(meta);
}

void RunWriter::begin(const RunMeta& meta) {
  if (impl_->file.ok() || impl_->finished) throw InternalError("RunWriter::begin on a run already begun");
  hid_t f = H5Fcreate(impl_->partial.string().c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw InputError(impl_->partial.string(), "cannot create file");
  impl_->file = Hid(f, H5Fclose);
  const std::string fname = impl_->partial.string();
  write_meta(f, fname, meta);
  impl_->frames = create_group(f, Where{fname, "/frames"});
  attr_i64(impl_->frames.get(), Where{fname, "/frames"}, "count", 0);
  check(H5Fflush(f, H5F_SCOPE_GLOBAL), Where{fname, "/"}, "flushing");
}

std::unique_ptr<RunWriter> RunWriter::resume(const std::filesystem::path& path, RunWriterOptions opts) {
  auto impl = std::make_unique<Impl>();
  impl->final_path = path;
  impl->partial = partial_of(path);
  impl->opts = opts;
  if (!std::filesystem::exists(impl->partial))
    throw InputError(impl->partial.string(), "no interrupted run to resume (file does not exist)");
  impl->file = open_file(impl->partial, H5F_ACC_RDWR);
  const std::string fname = impl->partial.string();
  (void)read_meta(impl->file.get(), fname);
  impl->frames = open_group(impl->file.get(), Where{fname, "/"}, "frames");
  impl->count = count_complete(impl->frames.get());
  // Drop every frame group after the last complete one (at most one: frames are sequential).
  for (const auto& name : link_names(impl->frames.get())) {
    char* end = nullptr;
    const unsigned long k = std::strtoul(name.c_str(), &end, 10);
    if (*end == '\0' && k >= impl->count)
      check(H5Ldelete(impl->frames.get(), name.c_str(), H5P_DEFAULT), Where{fname, "/frames/" + name},
            "dropping incomplete frame");
  }
  attr_i64(impl->frames.get(), Where{fname, "/frames"}, "count", static_cast<std::int64_t>(impl->count));
  check(H5Fflush(impl->file.get(), H5F_SCOPE_GLOBAL), Where{fname, "/"}, "flushing");
  return std::unique_ptr<RunWriter>(new RunWriter(std::move(impl)));
}

RunWriter::~RunWriter() = default;  // Hid closes the file; the .partial stays readable

void RunWriter::append(const Frame& frame) {
  if (impl_->finished) throw InternalError("RunWriter::append after finish()");
  if (!impl_->file.ok()) throw InternalError("RunWriter::append before begin()");
  const std::string fname = impl_->partial.string();
  validate_frame(frame, fname + ": frame " + std::to_string(impl_->count));
  const Where wf{fname, "/frames"};
  write_frame(impl_->frames.get(), wf, impl_->count, frame, impl_->opts.deflate_level);
  ++impl_->count;
  attr_i64(impl_->frames.get(), wf, "count", static_cast<std::int64_t>(impl_->count));
  check(H5Fflush(impl_->file.get(), H5F_SCOPE_GLOBAL), wf, "flushing");
}

std::size_t RunWriter::frame_count() const { return impl_->count; }
const std::filesystem::path& RunWriter::partial_path() const { return impl_->partial; }

void RunWriter::finish() {
  if (impl_->finished) return;
  impl_->frames.reset();
  impl_->file.reset();
  if (std::filesystem::exists(impl_->final_path) && !impl_->opts.overwrite)
    throw InputError(impl_->final_path.string(),
                     "output appeared while the run was written; result left in " + impl_->partial.string());
  std::error_code ec;
  std::filesystem::rename(impl_->partial, impl_->final_path, ec);
  if (ec)
    throw InputError(impl_->final_path.string(), "cannot rename " + impl_->partial.string() + ": " + ec.message());
  impl_->finished = true;
}

void RunWriter::discard() noexcept {
  if (impl_->finished) return;
  impl_->frames.reset();
  impl_->file.reset();
  std::error_code ec;
  std::filesystem::remove(impl_->partial, ec);  // nothing to do if it was never created
  impl_->finished = true;
}

std::size_t copy_frames(FrameSource& source, FrameSink& sink) {
  try {
    sink.begin(source.meta());
    while (std::optional<Frame> f = source.next()) sink.write(*f);
  } catch (...) {
    sink.discard();
    throw;
  }
  // Outside the try: a commit that fails says where the finished output was left.
  const std::size_t n = sink.frames_written();
  sink.commit();
  return n;
}

// ---- analysis tables ---------------------------------------------------------------------

void write_analysis_table(const std::filesystem::path& run_path, const std::string& name, const Table& table) {
  Hid file = open_file(run_path, H5F_ACC_RDWR);
  const std::string fname = run_path.string();
  const Where root{fname, "/"};
  Hid ag;
  if (exists(file.get(), "analysis")) {
    ag = open_group(file.get(), root, "analysis");
  } else {
    ag = create_group(file.get(), root.sub("analysis"));
  }
  const Where wa = root.sub("analysis");
  if (exists(ag.get(), name)) check(H5Ldelete(ag.get(), name.c_str(), H5P_DEFAULT), wa.sub(name), "replacing");
  const Where wt = wa.sub(name);
  Hid tg = create_group(ag.get(), wt);
  std::string order, absent;
  for (const auto& c : table.columns()) {
    order += (order.empty() ? "" : ",") + c.name;
    bool all_nan = true;
    for (double v : c.values) all_nan = all_nan && std::isnan(v);
    if (all_nan) absent += (absent.empty() ? "" : ",") + c.name;
    Eigen::VectorXd v = Eigen::Map<const Eigen::VectorXd>(c.values.data(), static_cast<Eigen::Index>(c.values.size()));
    write_vec(tg.get(), wt, c.name, v, 0);
    Hid ds(H5Dopen2(tg.get(), c.name.c_str(), H5P_DEFAULT), H5Dclose);
    attr_str(ds.get(), wt.sub(c.name), "units", c.unit);
  }
  attr_str(tg.get(), wt, "column_order", order);
  attr_str(tg.get(), wt, "absent", absent);
  check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), wt, "flushing");
}

}  // namespace tx
