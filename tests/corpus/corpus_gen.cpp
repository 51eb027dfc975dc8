// Generator of the corpus inputs that are binary or large (tests/corpus/README.md):
//
//   tx_corpus_gen h5 IN OUT OP...      copy of the HDF5 run IN with each OP applied, in order:
//     del:PATH                         delete a link (dataset, group)
//     retype:PATH:int64|float32|string same shape and values, another type
//     set:PATH:INDEX:VALUE             one element (flat index) of a dataset (nan, inf, -1, ...; int64 stays int64)
//     reshape:PATH:ROWS[xCOLS]         replaced by zeros of that shape (no COLS: 1-D)
//     attr:PATH:NAME:int|float|string:VALUE   set (replace) an attribute
//     delattr:PATH:NAME                delete an attribute
//     mv:FROM:TO                       move a link
//   tx_corpus_gen dump OUT ATOMS CUT   LAMMPS atom dump of ATOMS atoms (one frame); CUT = 1 cuts the last row
//   tx_corpus_gen labcsv OUT ROWS BAD  headerless lab CSV (axial mm, load kN, volume cm3) of ROWS rows;
//                                      BAD = 1 puts a non-number into the last row
#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

[[noreturn]] void fail(const std::string& m) { throw std::runtime_error(m); }

void check(herr_t r, const std::string& what) {
  if (r < 0) fail("HDF5 error: " + what);
}

std::pair<std::string, std::string> parent_and_name(const std::string& path) {
  const auto k = path.rfind('/');
  return {k == 0 ? "/" : path.substr(0, k), path.substr(k + 1)};
}

std::vector<hsize_t> dims_of(hid_t ds) {
  hid_t sp = H5Dget_space(ds);
  const int rank = H5Sget_simple_extent_ndims(sp);
  std::vector<hsize_t> d(static_cast<std::size_t>(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(sp, d.data(), nullptr);
  H5Sclose(sp);
  return d;
}

std::vector<double> read_doubles(hid_t f, const std::string& path, std::vector<hsize_t>& dims) {
  hid_t ds = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  if (ds < 0) fail("no dataset " + path);
  dims = dims_of(ds);
  hsize_t n = 1;
  for (hsize_t d : dims) n *= d;
  std::vector<double> v(n);
  if (n) check(H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "reading " + path);
  H5Dclose(ds);
  return v;
}

void write_dataset(hid_t f, const std::string& path, hid_t file_type, hid_t mem_type, const void* data,
                   const std::vector<hsize_t>& dims) {
  const auto [parent, name] = parent_and_name(path);
  hid_t g = H5Gopen2(f, parent.c_str(), H5P_DEFAULT);
  if (g < 0) fail("no group " + parent);
  if (H5Lexists(g, name.c_str(), H5P_DEFAULT) > 0) check(H5Ldelete(g, name.c_str(), H5P_DEFAULT), "deleting " + path);
  hid_t sp = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  hid_t ds = H5Dcreate2(g, name.c_str(), file_type, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (ds < 0) fail("cannot create " + path);
  hsize_t n = 1;
  for (hsize_t d : dims) n *= d;
  if (n) check(H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "writing " + path);
  H5Dclose(ds);
  H5Sclose(sp);
  H5Gclose(g);
}

void op_retype(hid_t f, const std::string& path, const std::string& type) {
  std::vector<hsize_t> dims;
  const std::vector<double> v = read_doubles(f, path, dims);
  if (type == "int64") {
    std::vector<long long> iv(v.begin(), v.end());
    write_dataset(f, path, H5T_STD_I64LE, H5T_NATIVE_LLONG, iv.data(), dims);
  } else if (type == "float32") {
    std::vector<float> fv(v.begin(), v.end());
    write_dataset(f, path, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, fv.data(), dims);
  } else if (type == "string") {
    const std::size_t width = 24;
    std::string buf(v.size() * width, '\0');
    for (std::size_t k = 0; k < v.size(); ++k) std::snprintf(&buf[k * width], width, "%.17g", v[k]);
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, width);
    write_dataset(f, path, t, t, buf.data(), dims);
    H5Tclose(t);
  } else {
    fail("retype: unknown type " + type);
  }
}

void op_set(hid_t f, const std::string& path, const std::string& index, const std::string& value) {
  std::vector<hsize_t> dims;
  std::vector<double> v = read_doubles(f, path, dims);
  const std::size_t k = std::stoul(index);
  if (k >= v.size()) fail("set: index " + index + " beyond " + path);
  v[k] = std::strtod(value.c_str(), nullptr);
  hid_t ds = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  hid_t t = H5Dget_type(ds);
  const bool integer = H5Tget_class(t) == H5T_INTEGER;
  H5Tclose(t);
  H5Dclose(ds);
  if (integer) {  // an index dataset stays int64
    std::vector<long long> iv(v.begin(), v.end());
    write_dataset(f, path, H5T_STD_I64LE, H5T_NATIVE_LLONG, iv.data(), dims);
  } else {
    write_dataset(f, path, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.data(), dims);
  }
}

void op_reshape(hid_t f, const std::string& path, const std::string& shape) {
  std::vector<hsize_t> dims;
  for (const std::string& d : split(shape, 'x')) dims.push_back(std::stoull(d));
  hsize_t n = 1;
  for (hsize_t d : dims) n *= d;
  const std::vector<double> zeros(n, 0.0);
  write_dataset(f, path, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, zeros.data(), dims);
}

void op_attr(hid_t f, const std::string& path, const std::string& name, const std::string& type,
             const std::string& value) {
  hid_t obj = H5Oopen(f, path.c_str(), H5P_DEFAULT);
  if (obj < 0) fail("no object " + path);
  if (H5Aexists(obj, name.c_str()) > 0) check(H5Adelete(obj, name.c_str()), "deleting attribute " + name);
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = -1;
  if (type == "int") {
    const long long v = std::stoll(value);
    a = H5Acreate2(obj, name.c_str(), H5T_STD_I64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
    check(H5Awrite(a, H5T_NATIVE_LLONG, &v), "writing attribute");
  } else if (type == "float") {
    const double v = std::strtod(value.c_str(), nullptr);
    a = H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
    check(H5Awrite(a, H5T_NATIVE_DOUBLE, &v), "writing attribute");
  } else if (type == "string") {
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    const char* p = value.c_str();
    a = H5Acreate2(obj, name.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT);
    check(H5Awrite(a, t, &p), "writing attribute");
    H5Tclose(t);
  } else {
    fail("attr: unknown type " + type);
  }
  H5Aclose(a);
  H5Sclose(sp);
  H5Oclose(obj);
}

int gen_h5(int argc, char** argv) {
  if (argc < 4) fail("usage: h5 IN OUT OP...");
  std::filesystem::copy_file(argv[2], argv[3], std::filesystem::copy_options::overwrite_existing);
  hid_t f = H5Fopen(argv[3], H5F_ACC_RDWR, H5P_DEFAULT);
  if (f < 0) fail(std::string("cannot open ") + argv[3]);
  for (int k = 4; k < argc; ++k) {
    const std::vector<std::string> p = split(argv[k], ':');
    if (p.empty()) fail("empty op");
    const std::string& op = p[0];
    if (op == "del" && p.size() == 2)
      check(H5Ldelete(f, p[1].c_str(), H5P_DEFAULT), "deleting " + p[1]);
    else if (op == "retype" && p.size() == 3)
      op_retype(f, p[1], p[2]);
    else if (op == "set" && p.size() == 4)
      op_set(f, p[1], p[2], p[3]);
    else if (op == "reshape" && p.size() == 3)
      op_reshape(f, p[1], p[2]);
    else if (op == "attr" && p.size() == 5)
      op_attr(f, p[1], p[2], p[3], p[4]);
    else if (op == "delattr" && p.size() == 3)
      check(H5Adelete_by_name(f, p[1].c_str(), p[2].c_str(), H5P_DEFAULT), "deleting attribute");
    else if (op == "mv" && p.size() == 3)
      check(H5Lmove(f, p[1].c_str(), f, p[2].c_str(), H5P_DEFAULT, H5P_DEFAULT), "moving " + p[1]);
    else
      fail("unknown or malformed op '" + std::string(argv[k]) + "'");
  }
  H5Fclose(f);
  return 0;
}

int gen_dump(int argc, char** argv) {
  if (argc != 5) fail("usage: dump OUT ATOMS CUT");
  const long n = std::atol(argv[3]);
  const bool cut = std::atoi(argv[4]) != 0;
  std::ofstream o(argv[2]);
  o << "ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ATOMS\n"
    << n << "\nITEM: BOX BOUNDS ff ff ff\n0 0.1\n0 0.1\n0 0.1\n"
    << "ITEM: ATOMS id type x y z radius\n";
  for (long i = 1; i <= n; ++i) {
    const double x = 1e-3 * static_cast<double>(i % 97), y = 1e-3 * static_cast<double>((i / 97) % 97),
                 z = 1e-3 * static_cast<double>(i / 9409);
    if (cut && i == n)
      o << i << " 1 " << x;  // the file ends inside the last row
    else
      o << i << " 1 " << x << " " << y << " " << z << " 0.0004\n";
  }
  return o ? 0 : 1;
}

int gen_labcsv(int argc, char** argv) {
  if (argc != 5) fail("usage: labcsv OUT ROWS BAD");
  const long n = std::atol(argv[3]);
  const bool bad = std::atoi(argv[4]) != 0;
  std::ofstream o(argv[2]);
  for (long i = 0; i < n; ++i) {
    const double d = 20.0 * static_cast<double>(i) / static_cast<double>(n);  // mm of a 200 mm sample
    if (bad && i == n - 1)
      o << d << ",x1.5," << -0.1 * d << "\n";
    else
      o << d << "," << 2.0 * std::sqrt(d + 0.01) << "," << -0.1 * d << "\n";
  }
  return o ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  try {
    const std::string what = argc > 1 ? argv[1] : "";
    if (what == "h5") return gen_h5(argc, argv);
    if (what == "dump") return gen_dump(argc, argv);
    if (what == "labcsv") return gen_labcsv(argc, argv);
    fail("usage: tx_corpus_gen h5|dump|labcsv ... (see the source)");
  } catch (const std::exception& e) {
    std::cerr << "tx_corpus_gen: " << e.what() << "\n";
    return 1;
  }
}
