#pragma once
// The HDF5 primitives of the run format (core/ only; the public face is core/run_io.hpp):
// owned ids, error locations, typed datasets and attributes with the checks every reader of
// the run format needs (shape, class, finite values are checked by validate_frame), and the
// two schema pieces both the writer (resume) and the reader need. Every failure is an
// InputError naming the file and the object path.
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/run.hpp"

namespace tx::h5io {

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

/// Where an HDF5 call failed: file plus object path; every failure becomes an InputError.
struct Where {
  std::string file;
  std::string path;  // "/frames/3/grains"
  Where sub(const std::string& name) const { return Where{file, path == "/" ? "/" + name : path + "/" + name}; }
  [[noreturn]] void fail(const std::string& what) const { throw InputError(file, path + ": " + what); }
};

void quiet_hdf5();
void check(herr_t r, const Where& w, const char* what);
/// Creates the group named by the last component of `w.path` in `parent`.
Hid create_group(hid_t parent, const Where& w);
bool exists(hid_t parent, const std::string& name);
Hid open_group(hid_t parent, const Where& w, const std::string& name);

// ---- writing
/// A rank-1 (cols == 0) or rank-2 dataset; deflated (with shuffle) from 4096 rows when deflate > 0.
void write_raw(hid_t parent, const Where& w, const std::string& name, hid_t mem_type, hid_t file_type, const void* data,
               hsize_t rows, hsize_t cols, int deflate);
void write_m3(hid_t g, const Where& w, const std::string& name, const Matrix3X& m, int deflate);
void write_vec(hid_t g, const Where& w, const std::string& name, const Eigen::VectorXd& v, int deflate);
void write_idx(hid_t g, const Where& w, const std::string& name, const IndexVector& v, int deflate);
/// Writes (replacing) an attribute: scalar, or `n` values.
void attr_raw(hid_t obj, const Where& w, const char* name, hid_t mem_type, hid_t file_type, const void* v,
              hsize_t n = 0);
void attr_f64(hid_t obj, const Where& w, const char* name, double v);
void attr_i64(hid_t obj, const Where& w, const char* name, std::int64_t v);
void attr_str(hid_t obj, const Where& w, const char* name, const std::string& v);
Hid vl_string_type();
void write_string_dataset(hid_t g, const Where& w, const std::string& name, const std::string& v);

// ---- reading
/// Opens a dataset and checks its shape: rank 1 (cols == 0) or rank 2 with `cols` columns;
/// `rows` < 0 means any number of rows. Returns the number of rows.
hsize_t open_checked(hid_t g, const Where& w, const std::string& name, hsize_t cols, long long rows, Hid& ds_out);
/// Reads `count` values after checking the dataset's class against `mem_type`'s.
void read_into(const Hid& ds, const Where& w, hid_t mem_type, void* buf, hsize_t count);
Matrix3X read_m3(hid_t g, const Where& w, const std::string& name, long long rows = -1);
Eigen::VectorXd read_vec(hid_t g, const Where& w, const std::string& name, long long rows = -1);
IndexVector read_idx(hid_t g, const Where& w, const std::string& name, long long rows = -1);
bool has_attr(hid_t obj, const char* name);
double attr_f64(hid_t obj, const Where& w, const char* name);
std::int64_t attr_i64(hid_t obj, const Where& w, const char* name);
std::string attr_str(hid_t obj, const Where& w, const char* name);
std::string read_string_dataset(hid_t g, const Where& w, const std::string& name);
/// Names of the attributes of an object, in name order.
std::vector<std::string> attr_names(hid_t obj);
/// Names of the links of a group, in name order.
std::vector<std::string> link_names(hid_t g);

// ---- files
/// Opens an existing file (H5F_ACC_RDONLY without HDF5's file lock, or H5F_ACC_RDWR), naming the
/// real cause of a failure (missing, a directory, permissions, not HDF5, truncated).
Hid open_file(const std::filesystem::path& path, unsigned flags);
std::filesystem::path partial_of(const std::filesystem::path& p);

// ---- run schema pieces shared by the writer and the reader (run_reader.cpp)
/// Checks the `format` and `schema_version` attributes and reads /meta.
RunMeta read_meta(hid_t file, const std::string& fname);
/// Number of leading frame groups whose `complete` attribute is 1.
std::size_t count_complete(hid_t frames);

}  // namespace tx::h5io
