// HDF5 run format v1 (docs/run-format.md) on the HDF5 C API.
//
// Crash safety: frames go to "<path>.partial"; each frame's group gets its `complete`
// attribute last, then the file is flushed. The default (earliest) file format is used on
// purpose: it has no superblock status flags, so a file left by a killed writer opens again
// without h5clear, and objects written after the last flush lie beyond the flushed EOA,
// where they cannot damage what was flushed.
#include "core/run_io.hpp"

#include <hdf5.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>
#include <system_error>

#include "core/error.hpp"

namespace tx {
namespace {

/// Owns an HDF5 id and closes it with the matching function.
class Hid {
 public:
  Hid() = default;
  Hid(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Hid(Hid&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = -1;
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  ~Hid() { reset(); }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

void quiet_hdf5() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

/// Where an HDF5 call failed: file plus object path; every failure becomes an InputError.
struct Where {
  std::string file;
  std::string path;  // "/frames/3/grains"
  Where sub(const std::string& name) const { return Where{file, path == "/" ? "/" + name : path + "/" + name}; }
  [[noreturn]] void fail(const std::string& what) const { throw InputError(file, path + ": " + what); }
};

void check(herr_t r, const Where& w, const char* what) {
  if (r < 0) w.fail(std::string("HDF5 error while ") + what);
}

Hid create_group(hid_t parent, const Where& w) {
  const std::string name = w.path.substr(w.path.rfind('/') + 1);
  hid_t g = H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) w.fail("cannot create group");
  return Hid(g, H5Gclose);
}

bool exists(hid_t parent, const std::string& name) { return H5Lexists(parent, name.c_str(), H5P_DEFAULT) > 0; }

Hid open_group(hid_t parent, const Where& w, const std::string& name) {
  const Where ws = w.sub(name);
  if (!exists(parent, name)) ws.fail("missing group");
  hid_t g = H5Gopen2(parent, name.c_str(), H5P_DEFAULT);
  if (g < 0) ws.fail("cannot open group (corrupt file?)");
  return Hid(g, H5Gclose);
}

// ---- writing -------------------------------------------------------------------------

void write_raw(hid_t parent, const Where& w, const std::string& name, hid_t mem_type, hid_t file_type, const void* data,
               hsize_t rows, hsize_t cols, int deflate) {
  const Where wd = w.sub(name);
  hsize_t dims[2] = {rows, cols};
  Hid space(H5Screate_simple(cols ? 2 : 1, dims, nullptr), H5Sclose);
  Hid dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (deflate > 0 && rows >= 4096) {
    hsize_t chunk[2] = {std::min<hsize_t>(rows, 16384), cols};
    check(H5Pset_chunk(dcpl.get(), cols ? 2 : 1, chunk), wd, "setting chunks");
    check(H5Pset_shuffle(dcpl.get()), wd, "setting shuffle");
    check(H5Pset_deflate(dcpl.get(), static_cast<unsigned>(deflate)), wd, "setting deflate");
  }
  Hid ds(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) wd.fail("cannot create dataset");
  if (rows * (cols ? cols : 1) > 0)
    check(H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), wd, "writing");
}

void write_m3(hid_t g, const Where& w, const std::string& name, const Matrix3X& m, int deflate) {
  write_raw(g, w, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, m.data(), static_cast<hsize_t>(m.cols()), 3, deflate);
}
void write_vec(hid_t g, const Where& w, const std::string& name, const Eigen::VectorXd& v, int deflate) {
  write_raw(g, w, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, v.data(), static_cast<hsize_t>(v.size()), 0, deflate);
}
void write_idx(hid_t g, const Where& w, const std::string& name, const IndexVector& v, int deflate) {
  write_raw(g, w, name, H5T_NATIVE_INT64, H5T_STD_I64LE, v.data(), v.size(), 0, deflate);
}
template <int R>
void write_imat(hid_t g, const Where& w, const std::string& name,
                const Eigen::Matrix<std::int64_t, R, Eigen::Dynamic>& m, int deflate) {
  write_raw(g, w, name, H5T_NATIVE_INT64, H5T_STD_I64LE, m.data(), static_cast<hsize_t>(m.cols()), R, deflate);
}

void attr_raw(hid_t obj, const Where& w, const char* name, hid_t mem_type, hid_t file_type, const void* v,
              hsize_t n = 0) {
  if (H5Aexists(obj, name) > 0) check(H5Adelete(obj, name), w, "replacing attribute");
  Hid space(n ? H5Screate_simple(1, &n, nullptr) : H5Screate(H5S_SCALAR), H5Sclose);
  Hid a(H5Acreate2(obj, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) w.fail(std::string("cannot create attribute ") + name);
  check(H5Awrite(a.get(), mem_type, v), w, "writing attribute");
}
void attr_f64(hid_t obj, const Where& w, const char* name, double v) {
  attr_raw(obj, w, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, &v);
}
void attr_i64(hid_t obj, const Where& w, const char* name, std::int64_t v) {
  attr_raw(obj, w, name, H5T_NATIVE_INT64, H5T_STD_I64LE, &v);
}
Hid vl_string_type() {
  Hid t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}
void attr_str(hid_t obj, const Where& w, const char* name, const std::string& v) {
  Hid t = vl_string_type();
  const char* p = v.c_str();
  attr_raw(obj, w, name, t.get(), t.get(), &p);
}
void write_string_dataset(hid_t g, const Where& w, const std::string& name, const std::string& v) {
  Hid t = vl_string_type();
  Hid space(H5Screate(H5S_SCALAR), H5Sclose);
  Hid ds(H5Dcreate2(g, name.c_str(), t.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) w.sub(name).fail("cannot create dataset");
  const char* p = v.c_str();
  check(H5Dwrite(ds.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p), w.sub(name), "writing");
}

// ---- reading -------------------------------------------------------------------------

std::string shape_str(const std::vector<hsize_t>& d) {
  std::ostringstream s;
  s << '(';
  for (std::size_t k = 0; k < d.size(); ++k) s << (k ? "," : "") << d[k];
  if (d.size() == 1) s << ',';
  s << ')';
  return s.str();
}

/// Opens a dataset and checks its shape: rank 1 (cols == 0) or rank 2 with `cols` columns;
/// `rows` < 0 means any number of rows. Returns the number of rows.
hsize_t open_checked(hid_t g, const Where& w, const std::string& name, hsize_t cols, long long rows, Hid& ds_out) {
  const Where wd = w.sub(name);
  if (!exists(g, name)) wd.fail("missing dataset");
  Hid ds(H5Dopen2(g, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) wd.fail("cannot open dataset (corrupt file?)");
  Hid space(H5Dget_space(ds.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0 || rank > 4) wd.fail("cannot read the dataspace (corrupt file?)");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  const int want_rank = cols ? 2 : 1;
  const std::string n = rows >= 0 ? std::to_string(rows) : "N";
  const std::string want = cols ? "(" + n + "," + std::to_string(cols) + ")" : "(" + n + ",)";
  if (rank != want_rank || (cols && dims[1] != cols) || (rows >= 0 && dims[0] != static_cast<hsize_t>(rows)))
    wd.fail("expected shape " + want + ", got " + shape_str(dims));
  ds_out = std::move(ds);
  return dims[0];
}

const char* class_name(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER: return "integer";
    case H5T_FLOAT: return "floating-point";
    case H5T_STRING: return "string";
    case H5T_COMPOUND: return "compound";
    case H5T_ENUM: return "enum";
    case H5T_ARRAY: return "array";
    default: return "non-numeric";
  }
}

void read_into(const Hid& ds, const Where& w, hid_t mem_type, void* buf, hsize_t count) {
  // The schema fixes each dataset's class (float64 values, int64 indices): HDF5 would convert
  // an integer radius silently and fail on strings with "cannot read".
  const H5T_class_t want = H5Tget_class(mem_type);
  Hid ft(H5Dget_type(ds.get()), H5Tclose);
  const H5T_class_t got = ft.ok() ? H5Tget_class(ft.get()) : H5T_NO_CLASS;
  if (got != want)
    w.fail(std::string("expected ") + class_name(want) + " values (" +
           (want == H5T_FLOAT            ? "float64"
            : H5Tget_size(mem_type) == 1 ? "int8"
                                         : "int64") +
           " in the run format), got a dataset of " + class_name(got) + " type");
  if (count == 0) return;
  if (H5Dread(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
    w.fail("cannot read data (truncated or corrupt file?)");
}

Matrix3X read_m3(hid_t g, const Where& w, const std::string& name, long long rows = -1) {
  Hid ds;
  const hsize_t n = open_checked(g, w, name, 3, rows, ds);
  Matrix3X m(3, static_cast<Eigen::Index>(n));
  read_into(ds, w.sub(name), H5T_NATIVE_DOUBLE, m.data(), n);
  return m;
}
Eigen::VectorXd read_vec(hid_t g, const Where& w, const std::string& name, long long rows = -1) {
  Hid ds;
  const hsize_t n = open_checked(g, w, name, 0, rows, ds);
  Eigen::VectorXd v(static_cast<Eigen::Index>(n));
  read_into(ds, w.sub(name), H5T_NATIVE_DOUBLE, v.data(), n);
  return v;
}
IndexVector read_idx(hid_t g, const Where& w, const std::string& name, long long rows = -1) {
  Hid ds;
  const hsize_t n = open_checked(g, w, name, 0, rows, ds);
  IndexVector v(n);
  read_into(ds, w.sub(name), H5T_NATIVE_INT64, v.data(), n);
  return v;
}
template <int R>
Eigen::Matrix<std::int64_t, R, Eigen::Dynamic> read_imat(hid_t g, const Where& w, const std::string& name) {
  Hid ds;
  const hsize_t n = open_checked(g, w, name, R, -1, ds);
  Eigen::Matrix<std::int64_t, R, Eigen::Dynamic> m(R, static_cast<Eigen::Index>(n));
  read_into(ds, w.sub(name), H5T_NATIVE_INT64, m.data(), n);
  return m;
}

bool has_attr(hid_t obj, const char* name) { return H5Aexists(obj, name) > 0; }

template <class T>
T read_attr_num(hid_t obj, const Where& w, const char* name, hid_t mem_type) {
  if (!has_attr(obj, name)) w.fail(std::string("missing attribute '") + name + "'");
  Hid a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  Hid ft(a.ok() ? H5Aget_type(a.get()) : -1, H5Tclose);
  if (ft.ok() && H5Tget_class(ft.get()) != H5Tget_class(mem_type))
    w.fail(std::string("attribute '") + name + "': expected " + class_name(H5Tget_class(mem_type)) + " value, got " +
           class_name(H5Tget_class(ft.get())));
  T v{};
  if (!a.ok() || H5Aread(a.get(), mem_type, &v) < 0) w.fail(std::string("cannot read attribute '") + name + "'");
  return v;
}
double attr_f64(hid_t obj, const Where& w, const char* name) {
  return read_attr_num<double>(obj, w, name, H5T_NATIVE_DOUBLE);
}
std::int64_t attr_i64(hid_t obj, const Where& w, const char* name) {
  return read_attr_num<std::int64_t>(obj, w, name, H5T_NATIVE_INT64);
}
std::string attr_str(hid_t obj, const Where& w, const char* name) {
  if (!has_attr(obj, name)) w.fail(std::string("missing attribute '") + name + "'");
  Hid a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  Hid ft(H5Aget_type(a.get()), H5Tclose);
  if (!a.ok() || !ft.ok() || H5Tget_class(ft.get()) != H5T_STRING)
    w.fail(std::string("attribute '") + name + "' is not a string");
  if (H5Tis_variable_str(ft.get()) > 0) {
    Hid t = vl_string_type();
    H5Tset_cset(t.get(), H5Tget_cset(ft.get()));  // ASCII or UTF-8 as stored (HDF5 does not convert)
    char* p = nullptr;
    if (H5Aread(a.get(), t.get(), &p) < 0) w.fail(std::string("cannot read attribute '") + name + "'");
    std::string s = p ? p : "";
    H5free_memory(p);
    return s;
  }
  const std::size_t n = H5Tget_size(ft.get());
  std::string s(n, '\0');
  Hid t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), n);
  if (H5Aread(a.get(), t.get(), s.data()) < 0) w.fail(std::string("cannot read attribute '") + name + "'");
  s.resize(std::strlen(s.c_str()));
  return s;
}
std::string read_string_dataset(hid_t g, const Where& w, const std::string& name) {
  Hid ds(H5Dopen2(g, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) w.sub(name).fail("cannot open dataset");
  Hid ft(H5Dget_type(ds.get()), H5Tclose);
  if (!ft.ok() || H5Tget_class(ft.get()) != H5T_STRING || H5Tis_variable_str(ft.get()) <= 0)
    w.sub(name).fail("expected a variable-length string");
  Hid t = vl_string_type();
  H5Tset_cset(t.get(), H5Tget_cset(ft.get()));
  char* p = nullptr;
  if (H5Dread(ds.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p) < 0) w.sub(name).fail("cannot read string");
  std::string s = p ? p : "";
  H5free_memory(p);
  return s;
}

/// Names of the attributes of an object, in creation order is not guaranteed; name order.
std::vector<std::string> attr_names(hid_t obj) {
  std::vector<std::string> names;
  H5O_info_t info;
  if (H5Oget_info2(obj, &info, H5O_INFO_NUM_ATTRS) < 0) return names;
  for (hsize_t k = 0; k < info.num_attrs; ++k) {
    char buf[512];
    if (H5Aget_name_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, k, buf, sizeof buf, H5P_DEFAULT) >= 0)
      names.emplace_back(buf);
  }
  return names;
}
std::vector<std::string> link_names(hid_t g) {
  std::vector<std::string> names;
  H5G_info_t info;
  if (H5Gget_info(g, &info) < 0) return names;
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    char buf[512];
    if (H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, buf, sizeof buf, H5P_DEFAULT) >= 0)
      names.emplace_back(buf);
  }
  return names;
}

// ---- meta and frames -------------------------------------------------------------------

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
  {
    Hid gg = open_group(g.get(), w, "grains");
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
  if (exists(g.get(), "groups")) {
    Hid gg = open_group(g.get(), w, "groups");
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
  if (exists(g.get(), "membrane")) {
    Hid mg = open_group(g.get(), w, "membrane");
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
  if (exists(g.get(), "platens")) {
    Hid pg = open_group(g.get(), w, "platens");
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
  if (exists(g.get(), "energy")) {
    Hid eg = open_group(g.get(), w, "energy");
    const Where we = w.sub("energy");
    EnergyBudget e;
    e.boundary_work = attr_f64(eg.get(), we, "boundary_work");
    e.elastic = attr_f64(eg.get(), we, "elastic");
    e.kinetic = attr_f64(eg.get(), we, "kinetic");
    e.dissipated = attr_f64(eg.get(), we, "dissipated");
    f.energy = e;
  }
  if (exists(g.get(), "scalars")) {
    Hid sg = open_group(g.get(), w, "scalars");
    const Where ws = w.sub("scalars");
    for (const auto& name : attr_names(sg.get())) f.scalars[name] = attr_f64(sg.get(), ws, name.c_str());
  }
  if (exists(g.get(), "restart")) {
    Hid rg = open_group(g.get(), w, "restart");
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
  validate_frame(f, wf.file + ": " + w.path);
  return f;
}

Hid open_file(const std::filesystem::path& path, unsigned flags) {
  quiet_hdf5();
  if (!std::filesystem::exists(path)) throw InputError(path.string(), "no such file");
  if (std::filesystem::is_directory(path)) throw InputError(path.string(), "is a directory, expected an HDF5 run file");
  // Name the real cause before HDF5 can only say "not HDF5": permissions, then the signature.
  if (::access(path.c_str(), R_OK) != 0)
    throw InputError(path.string(), std::string("cannot read the file: ") + std::strerror(errno));
  if (flags != H5F_ACC_RDONLY && ::access(path.c_str(), W_OK) != 0)
    throw InputError(path.string(), std::string("cannot open the file for writing: ") + std::strerror(errno) +
                                        " (a read-only file or folder)");
  if (H5Fis_hdf5(path.string().c_str()) <= 0)
    throw InputError(path.string(), std::filesystem::file_size(path) == 0
                                        ? "empty file (0 bytes), expected an HDF5 run"
                                        : "not a readable HDF5 file (truncated, corrupt or not HDF5)");
  // Readers do not take HDF5's file lock, so a run can be inspected while its writer is still
  // appending (frames count only once their `complete` attribute is written).
  Hid fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (flags == H5F_ACC_RDONLY) H5Pset_file_locking(fapl.get(), false, true);
  hid_t f = H5Fopen(path.string().c_str(), flags, fapl.get());
  if (f < 0)
    throw InputError(path.string(), flags == H5F_ACC_RDONLY
                                        ? "cannot open HDF5 file (truncated or corrupt?)"
                                        : "cannot open HDF5 file for writing (open in another program, or corrupt?)");
  return Hid(f, H5Fclose);
}

std::filesystem::path partial_of(const std::filesystem::path& p) {
  std::filesystem::path q = p;
  q += ".partial";
  return q;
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

RunWriter::RunWriter(const std::filesystem::path& path, const RunMeta& meta, RunWriterOptions opts)
    : impl_(std::make_unique<Impl>()) {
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
