// HDF5 primitives of the run format (core/hdf5_io.hpp).
#include "core/hdf5_io.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>

namespace tx::h5io {

void quiet_hdf5() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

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

void attr_raw(hid_t obj, const Where& w, const char* name, hid_t mem_type, hid_t file_type, const void* v, hsize_t n) {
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

static std::string shape_str(const std::vector<hsize_t>& d) {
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

static const char* class_name(H5T_class_t c) {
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

Matrix3X read_m3(hid_t g, const Where& w, const std::string& name, long long rows) {
  Hid ds;
  const hsize_t n = open_checked(g, w, name, 3, rows, ds);
  Matrix3X m(3, static_cast<Eigen::Index>(n));
  read_into(ds, w.sub(name), H5T_NATIVE_DOUBLE, m.data(), n);
  return m;
}
Eigen::VectorXd read_vec(hid_t g, const Where& w, const std::string& name, long long rows) {
  Hid ds;
  const hsize_t n = open_checked(g, w, name, 0, rows, ds);
  Eigen::VectorXd v(static_cast<Eigen::Index>(n));
  read_into(ds, w.sub(name), H5T_NATIVE_DOUBLE, v.data(), n);
  return v;
}
IndexVector read_idx(hid_t g, const Where& w, const std::string& name, long long rows) {
  Hid ds;
  const hsize_t n = open_checked(g, w, name, 0, rows, ds);
  IndexVector v(n);
  read_into(ds, w.sub(name), H5T_NATIVE_INT64, v.data(), n);
  return v;
}

bool has_attr(hid_t obj, const char* name) { return H5Aexists(obj, name) > 0; }

template <class T>
static T read_attr_num(hid_t obj, const Where& w, const char* name, hid_t mem_type) {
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

}  // namespace tx::h5io
