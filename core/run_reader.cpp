// The HDF5 run reader (schema v1, docs/run-format.md): every dataset's shape and class
// checked, errors naming the file and the dataset.
#include <cstring>
#include <sstream>

#include "core/hdf5_io.hpp"
#include "core/run_io.hpp"

namespace tx {
namespace h5io {

RunMeta read_meta(hid_t file, const std::string& fname) {
  const Where root{fname, "/"};
  if (!has_attr(file, "format") || attr_str(file, root, "format") != "triaxkit-run")
    root.fail("not a triaxkit run file (attribute 'format' is not \"triaxkit-run\")");
  const auto version = attr_i64(file, root, "schema_version");
  if (version != RunMeta::kSchemaVersion)
    root.fail("schema_version " + std::to_string(version) + " is not supported (this build reads version " +
              std::to_string(RunMeta::kSchemaVersion) + ")");
  RunMeta m;
  Hid g = open_group(file, root, "meta");
  const Where wm = root.sub("meta");
  m.name = attr_str(g.get(), wm, "name");
  m.producer = attr_str(g.get(), wm, "producer");
  m.producer_version = attr_str(g.get(), wm, "producer_version");
  m.lateral_boundary = attr_str(g.get(), wm, "lateral_boundary");
  m.initial_height = attr_f64(g.get(), wm, "initial_height");
  m.initial_diameter = attr_f64(g.get(), wm, "initial_diameter");
  m.confining_pressure = attr_f64(g.get(), wm, "confining_pressure");
  m.timestep = attr_f64(g.get(), wm, "timestep");
  m.scene_text = read_string_dataset(g.get(), wm, "scene_text");
  if (exists(g.get(), "membrane")) {
    Hid mg = open_group(g.get(), wm, "membrane");
    const Where w = wm.sub("membrane");
    MembraneParams p;
    p.model = attr_str(mg.get(), w, "model");
    p.youngs_modulus = attr_f64(mg.get(), w, "youngs_modulus");
    p.poisson_ratio = attr_f64(mg.get(), w, "poisson_ratio");
    p.thickness = attr_f64(mg.get(), w, "thickness");
    m.membrane = p;
  }
  if (exists(g.get(), "gravity")) m.gravity = Eigen::Vector3d(read_vec(g.get(), wm, "gravity", 3));
  if (exists(g.get(), "provenance")) {
    Hid pg = open_group(g.get(), wm, "provenance");
    const Where wp = wm.sub("provenance");
    for (const auto& k : attr_names(pg.get())) m.provenance[k] = attr_str(pg.get(), wp, k.c_str());
  }
  return m;
}

bool frame_complete(hid_t frames, std::size_t k) {
  const std::string name = std::to_string(k);
  if (!exists(frames, name)) return false;
  Hid g(H5Gopen2(frames, name.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g.ok() || !has_attr(g.get(), "complete")) return false;
  Hid a(H5Aopen(g.get(), "complete", H5P_DEFAULT), H5Aclose);
  std::int64_t v = 0;
  return a.ok() && H5Aread(a.get(), H5T_NATIVE_INT64, &v) >= 0 && v == 1;
}

std::size_t count_complete(hid_t frames) {
  std::size_t n = 0;
  while (frame_complete(frames, n)) ++n;
  return n;
}

}  // namespace h5io

namespace {

using namespace h5io;

template <int R>
Eigen::Matrix<std::int64_t, R, Eigen::Dynamic> read_imat(hid_t g, const Where& w, const std::string& name) {
  Hid ds;
  const hsize_t n = open_checked(g, w, name, R, -1, ds);
  Eigen::Matrix<std::int64_t, R, Eigen::Dynamic> m(R, static_cast<Eigen::Index>(n));
  read_into(ds, w.sub(name), H5T_NATIVE_INT64, m.data(), n);
  return m;
}

// The steps of read_frame: one per group of a frame (docs/run-format.md), each reading into `f`.
void read_grains(hid_t g, const Where& w, Frame& f) {
  Hid gg = open_group(g, w, "grains");
  const Where wg = w.sub("grains");
  f.grains.position = read_m3(gg.get(), wg, "position");
  const auto n = static_cast<long long>(f.grains.position.cols());
  if (n == 0) wg.sub("position").fail("the frame has no grains (0 rows): nothing to analyse");
  if (exists(gg.get(), "velocity")) f.grains.velocity = read_m3(gg.get(), wg, "velocity", n);
  if (exists(gg.get(), "angular_velocity")) f.grains.angular_velocity = read_m3(gg.get(), wg, "angular_velocity", n);
  f.grains.radius = read_vec(gg.get(), wg, "radius", n);
  if (exists(gg.get(), "mass")) f.grains.mass = read_vec(gg.get(), wg, "mass", n);
  if (exists(gg.get(), "id")) f.grains.id = read_idx(gg.get(), wg, "id", n);
  if (exists(gg.get(), "resultant")) f.grain_resultant = read_m3(gg.get(), wg, "resultant", n);
}

void read_groups(hid_t g, const Where& w, Frame& f) {
  Hid gg = open_group(g, w, "groups");
  const Where wg = w.sub("groups");
  for (const auto& gname : link_names(gg.get())) {
    ForceGroup grp;
    try {
      grp = group_from_name(gname);
    } catch (const InputError& e) {
      wg.sub(gname).fail(e.message());
    }
    Hid sg = open_group(gg.get(), wg, gname);
    const Where ws = wg.sub(gname);
    ForceSet fs;
    fs.force = read_m3(sg.get(), ws, "force");
    const auto c = static_cast<long long>(fs.force.cols());
    fs.point = read_m3(sg.get(), ws, "point", c);
    if (exists(sg.get(), "branch")) fs.branch = read_m3(sg.get(), ws, "branch", c);
    fs.body = read_idx(sg.get(), ws, "body", c);
    fs.other = read_idx(sg.get(), ws, "other", c);
    f.groups.emplace(grp, std::move(fs));
  }
}

void read_membrane(hid_t g, const Where& w, Frame& f) {
  Hid mg = open_group(g, w, "membrane");
  const Where wm = w.sub("membrane");
  MembraneState ms;
  const std::string kind = attr_str(mg.get(), wm, "kind");
  if (kind == "faceted")
    ms.kind = MembraneKind::faceted;
  else if (kind == "bonded")
    ms.kind = MembraneKind::bonded;
  else
    wm.fail("attribute 'kind' = \"" + kind + "\": expected \"faceted\" or \"bonded\"");
  ms.node_position = read_m3(mg.get(), wm, "node_position");
  const auto m = static_cast<long long>(ms.node_position.cols());
  if (exists(mg.get(), "node_velocity")) ms.node_velocity = read_m3(mg.get(), wm, "node_velocity", m);
  if (exists(mg.get(), "node_mass")) ms.node_mass = read_vec(mg.get(), wm, "node_mass", m);
  if (exists(mg.get(), "node_radius")) ms.node_radius = read_vec(mg.get(), wm, "node_radius", m);
  if (exists(mg.get(), "node_ring")) {
    Hid ds;
    const hsize_t n = open_checked(mg.get(), wm, "node_ring", 0, m, ds);
    ms.node_ring.resize(n);
    read_into(ds, wm.sub("node_ring"), H5T_NATIVE_INT8, ms.node_ring.data(), n);
  }
  if (exists(mg.get(), "facets")) ms.facets = read_imat<3>(mg.get(), wm, "facets");
  if (exists(mg.get(), "bonds")) ms.bonds = read_imat<2>(mg.get(), wm, "bonds");
  if (exists(mg.get(), "resultant")) f.membrane_resultant = read_m3(mg.get(), wm, "resultant", m);
  f.membrane = std::move(ms);
}

void read_platens(hid_t g, const Where& w, Frame& f) {
  Hid pg = open_group(g, w, "platens");
  const Where wp = w.sub("platens");
  const Eigen::VectorXd zz = read_vec(pg.get(), wp, "z", 2);
  const Eigen::VectorXd vv = read_vec(pg.get(), wp, "velocity", 2);
  const Matrix3X ff = read_m3(pg.get(), wp, "force", 2);
  PlatenState p;
  p.bottom_z = zz[0];
  p.top_z = zz[1];
  p.bottom_velocity = vv[0];
  p.top_velocity = vv[1];
  p.bottom_force = ff.col(0);
  p.top_force = ff.col(1);
  f.platens = p;
}

void read_energy(hid_t g, const Where& w, Frame& f) {
  Hid eg = open_group(g, w, "energy");
  const Where we = w.sub("energy");
  EnergyBudget e;
  e.boundary_work = attr_f64(eg.get(), we, "boundary_work");
  e.elastic = attr_f64(eg.get(), we, "elastic");
  e.kinetic = attr_f64(eg.get(), we, "kinetic");
  e.dissipated = attr_f64(eg.get(), we, "dissipated");
  f.energy = e;
}

void read_scalars(hid_t g, const Where& w, Frame& f) {
  Hid sg = open_group(g, w, "scalars");
  const Where ws = w.sub("scalars");
  for (const auto& name : attr_names(sg.get())) f.scalars[name] = attr_f64(sg.get(), ws, name.c_str());
}

void read_restart(hid_t g, const Where& w, Frame& f) {
  Hid rg = open_group(g, w, "restart");
  const Where wr = w.sub("restart");
  for (const auto& name : link_names(rg.get())) {
    const Where wd = wr.sub(name);
    Hid ds(H5Dopen2(rg.get(), name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!ds.ok()) wd.fail("cannot open dataset");
    Hid space(H5Dget_space(ds.get()), H5Sclose);
    hsize_t dims[2] = {0, 0};
    if (H5Sget_simple_extent_ndims(space.get()) != 2) wd.fail("expected a 2-D dataset");
    H5Sget_simple_extent_dims(space.get(), dims, nullptr);
    Eigen::MatrixXd m(static_cast<Eigen::Index>(dims[1]), static_cast<Eigen::Index>(dims[0]));
    read_into(ds, wd, H5T_NATIVE_DOUBLE, m.data(), dims[0] * dims[1]);
    f.restart.emplace(name, std::move(m));
  }
  for (const auto& name : attr_names(rg.get())) f.restart_attributes[name] = attr_f64(rg.get(), wr, name.c_str());
}

Frame read_frame(hid_t frames, const Where& wf, std::size_t k) {
  const std::string name = std::to_string(k);
  const Where w = wf.sub(name);
  Hid g = open_group(frames, wf, name);
  Frame f;
  f.step = attr_i64(g.get(), w, "step");
  f.time = attr_f64(g.get(), w, "time");
  const auto st = attr_i64(g.get(), w, "stage");
  if (st < 0 || st > 3) w.fail("attribute 'stage' = " + std::to_string(st) + " is not 0..3");
  f.stage = static_cast<Stage>(st);
  read_grains(g.get(), w, f);
  using Step = void (*)(hid_t, const Where&, Frame&);
  static const std::pair<const char*, Step> kOptional[] = {{"groups", read_groups},   {"membrane", read_membrane},
                                                           {"platens", read_platens}, {"energy", read_energy},
                                                           {"scalars", read_scalars}, {"restart", read_restart}};
  for (const auto& [group, step] : kOptional)
    if (exists(g.get(), group)) step(g.get(), w, f);
  validate_frame(f, wf.file + ": " + w.path);
  return f;
}

}  // namespace

// ---- RunReader -------------------------------------------------------------------------

struct RunReader::Impl {
  std::filesystem::path path;
  Hid file, frames;
  RunMeta meta;
  std::size_t count = 0, next = 0;
};

RunReader::RunReader(const std::filesystem::path& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->file = open_file(path, H5F_ACC_RDONLY);
  const std::string fname = path.string();
  impl_->meta = read_meta(impl_->file.get(), fname);
  impl_->frames = open_group(impl_->file.get(), Where{fname, "/"}, "frames");
  impl_->count = count_complete(impl_->frames.get());
}
RunReader::~RunReader() = default;
const RunMeta& RunReader::meta() const { return impl_->meta; }
std::size_t RunReader::frame_count() const { return impl_->count; }
const std::filesystem::path& RunReader::path() const { return impl_->path; }

Frame RunReader::frame(std::size_t k) const {
  if (k >= impl_->count)
    throw InputError(impl_->path.string(), "frame " + std::to_string(k) + " does not exist (the run has " +
                                               std::to_string(impl_->count) + " complete frames)");
  return read_frame(impl_->frames.get(), Where{impl_->path.string(), "/frames"}, k);
}

std::optional<Frame> RunReader::next() {
  if (impl_->next >= impl_->count) return std::nullopt;
  return frame(impl_->next++);
}

Table read_analysis_table(const std::filesystem::path& run_path, const std::string& name) {
  Hid file = open_file(run_path, H5F_ACC_RDONLY);
  const std::string fname = run_path.string();
  const Where root{fname, "/"};
  Hid ag = open_group(file.get(), root, "analysis");
  Hid tg = open_group(ag.get(), root.sub("analysis"), name);
  const Where wt = root.sub("analysis").sub(name);
  const std::string order = attr_str(tg.get(), wt, "column_order");
  Table t;
  std::stringstream ss(order);
  std::string col;
  while (std::getline(ss, col, ',')) {
    const Eigen::VectorXd v = read_vec(tg.get(), wt, col);
    Hid ds(H5Dopen2(tg.get(), col.c_str(), H5P_DEFAULT), H5Dclose);
    Column& c = t.add(col, attr_str(ds.get(), wt.sub(col), "units"));
    c.values.assign(v.data(), v.data() + v.size());
  }
  return t;
}

}  // namespace tx
