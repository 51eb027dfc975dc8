// LAMMPS reference dumps (../shared/reference/lammps/README.md, "Dump files"): 500 grains in a
// periodic box, frames at steps 2000..10000, dt = 2e-7 s; contacts.local = pair granular normal
// + tangential force on atom i and p10-p12 = x_i - x_j; stress.txt = LAMMPS' virial pressure.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"
#include "readers/dump_frame.hpp"
#include "readers/lammps_dump_reader.hpp"
#include "readers_test_util.hpp"

using namespace tx;
using namespace tx::readers;
using ::testing::HasSubstr;

namespace {

ReaderOptions lammps_opts() {
  ReaderOptions o;
  o.pair_files = {test::sample("lammps/contacts_2frames.local.gz")};
  o.timestep = 2e-7;
  return o;
}

/// stress.txt row: step lx ly lz pxx pyy pzz pxy pxz pyz Z
std::vector<std::vector<double>> stress_rows() {
  std::vector<std::vector<double>> rows;
  for (const std::string& l : test::lines(test::slurp(test::sample("lammps/stress.txt")))) {
    if (l.empty() || l[0] == '#') continue;
    std::istringstream s(l);
    std::vector<double> r;
    double v;
    while (s >> v) r.push_back(v);
    rows.push_back(r);
  }
  return rows;
}

std::string error_of(const std::filesystem::path& atoms, const ReaderOptions& o) {
  try {
    LammpsDumpSource src({atoms}, o, DumpFlavor::lammps);
    while (src.next()) {}
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(LammpsDumpReader, CountsStepsAndValuesAtKnownRows) {
  LammpsDumpSource src({test::sample("lammps/atoms_2frames.lammpstrj.gz")}, lammps_opts(), DumpFlavor::lammps);
  EXPECT_EQ(src.meta().producer, "lammps");
  EXPECT_EQ(src.meta().lateral_boundary, "periodic");
  EXPECT_EQ(src.meta().provenance.at("box_flags"), "pp pp pp");
  EXPECT_THAT(src.meta().provenance.at("units"), HasSubstr("si"));
  std::optional<Frame> f = src.next();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->step, 2000);
  EXPECT_DOUBLE_EQ(f->time, 2000 * 2e-7);
  ASSERT_EQ(f->grains.size(), 500u);
  // Sorted by id: row 0 is atom 1.
  EXPECT_EQ(f->grains.id[0], 1);
  EXPECT_DOUBLE_EQ(f->grains.position(0, 0), 0.0006912658298);
  EXPECT_DOUBLE_EQ(f->grains.position(1, 0), 0.01275102683);
  EXPECT_DOUBLE_EQ(f->grains.radius(0), 0.0008715373051);
  EXPECT_DOUBLE_EQ(f->grains.mass(0), 7.348393886e-06);
  ASSERT_TRUE(f->grain_resultant);
  EXPECT_DOUBLE_EQ((*f->grain_resultant)(0, 0), 6.05132341e-06);
  // Periodic packing: only group (3) and the grain resultants; no walls, no membrane.
  EXPECT_EQ(f->groups.size(), 1u);
  ASSERT_TRUE(f->has(ForceGroup::grain_grain));
  EXPECT_FALSE(f->has(ForceGroup::platen_grain));
  EXPECT_FALSE(f->membrane);
  const ForceSet& c = f->groups.at(ForceGroup::grain_grain);
  ASSERT_EQ(c.size(), 1466u);
  // First contact row: "2 3 ... fx fy fz = -0.2568243833 -0.02610919486 0.003581062585,
  // p1 p2 p3 = -0.0004442542718 0.004566981785 0.001436692786, p4 = 0.004808198274,
  // p10..12 = x_i - x_j = -0.001616733344 ..."
  EXPECT_EQ(f->grains.id[static_cast<std::size_t>(c.body[0])], 2);
  EXPECT_EQ(f->grains.id[static_cast<std::size_t>(c.other[0])], 3);
  EXPECT_DOUBLE_EQ(c.force(0, 0), -0.2568243833 + -0.0004442542718);
  EXPECT_DOUBLE_EQ(c.branch(0, 0), 0.001616733344);
  std::optional<Frame> f2 = src.next();
  ASSERT_TRUE(f2);
  EXPECT_EQ(f2->step, 4000);
  EXPECT_EQ(f2->groups.at(ForceGroup::grain_grain).size(), 1308u);
  EXPECT_FALSE(src.next());
}

TEST(LammpsDumpReader, LoveWeberStressOfEachFrameMatchesLammpsVirialPressure) {
  // README: (1/V) sum F_i (x) (x_i - x_j) reproduces stress.txt to 1e-5 relative. That holds
  // for step 2000 (before fix deform starts); in the deforming frames the raw files themselves
  // (checked independently with numpy) differ: contacts miss ~7e-3 N of each atom's force and
  // the stress by 2.5e-4 relative (pair/local re-evaluates damping at output time).
  std::vector<std::vector<double>> rows = stress_rows();
  LammpsDumpSource src({test::sample("lammps/atoms_2frames.lammpstrj.gz")}, lammps_opts(), DumpFlavor::lammps);
  std::size_t k = 0;
  while (std::optional<Frame> f = src.next()) {
    const std::vector<double>& r = rows.at(k++);
    ASSERT_EQ(static_cast<double>(f->step), r[0]);
    const double lx = f->scalars.at("box_xhi") - f->scalars.at("box_xlo");
    const double ly = f->scalars.at("box_yhi") - f->scalars.at("box_ylo");
    const double lz = f->scalars.at("box_zhi") - f->scalars.at("box_zlo");
    EXPECT_NEAR(lx, r[1], 1e-12);
    EXPECT_NEAR(lz, r[3], 1e-12);
    // Compression positive: sigma = -(1/V) sum f (x) b.
    Eigen::Matrix3d sigma = -test::pair_sum(f->groups.at(ForceGroup::grain_grain)) / (lx * ly * lz);
    Eigen::Matrix3d p;
    p << r[4], r[7], r[8], r[7], r[5], r[9], r[8], r[9], r[6];
    // Issue 15: the periodic box is the sample: its volume and its length along the axis.
    EXPECT_DOUBLE_EQ(f->scalars.at("sample_volume"), lx * ly * lz);
    EXPECT_DOUBLE_EQ(f->scalars.at("sample_height"), lz);
    const bool before_deform = f->step == 2000;
    EXPECT_LT(test::rel_err(sigma, p), before_deform ? 1e-5 : 5e-4) << "step " << f->step << "\n"
                                                                    << sigma << "\nvs\n"
                                                                    << p;
    // The per-contact forces rebuild each atom's total force (README: to 1.6e-10 N).
    Eigen::Matrix3Xd sum = test::pair_force_per_grain(f->groups.at(ForceGroup::grain_grain), f->grains.size());
    EXPECT_LT((sum - *f->grain_resultant).cwiseAbs().maxCoeff(), before_deform ? 1e-9 : 1e-2);
  }
  EXPECT_EQ(k, 2u);
}

TEST(LammpsDumpReader, ReadsLammpsOwnGzipWithOtherColumns) {
  LammpsDumpSource src({test::sample("lammps/atoms_g6.lammpstrj.gz")}, ReaderOptions{}, DumpFlavor::lammps);
  int n = 0;
  std::optional<Frame> last;
  while (std::optional<Frame> f = src.next()) {
    ++n;
    EXPECT_EQ(f->grains.size(), 500u);
    EXPECT_EQ(f->grains.mass.size(), 0);  // no mass column: left out, not zero-filled
    EXPECT_EQ(f->grains.angular_velocity.cols(), 500);
    EXPECT_TRUE(f->groups.empty());
    last = std::move(f);
  }
  EXPECT_EQ(n, 5);
  ASSERT_TRUE(last);
  EXPECT_EQ(last->step, 10000);
  // Last row of the file: "500 1 0.0120512 0.0107566 0.0114105 ... -6.18877"
  EXPECT_EQ(last->grains.id[499], 500);
  EXPECT_DOUBLE_EQ(last->grains.position(0, 499), 0.0120512);
  EXPECT_DOUBLE_EQ(last->grains.angular_velocity(2, 499), -6.18877);
  EXPECT_DOUBLE_EQ(last->grains.radius(499), 0.000828595);
}

TEST(LammpsDumpReader, ConvertsUnitsAtTheBoundary) {
  ReaderOptions o;
  o.units = "cgs";  // pretend the file is in cm, g, s, dyne
  LammpsDumpSource src({test::sample("lammps/atoms_g6.lammpstrj.gz")}, o, DumpFlavor::lammps);
  std::optional<Frame> f = src.next();
  ASSERT_TRUE(f);
  EXPECT_DOUBLE_EQ(f->grains.position(0, 0), 0.000691266 * 1e-2);
  EXPECT_DOUBLE_EQ((*f->grain_resultant)(0, 0), 6.05132e-06 * 1e-5);
  EXPECT_DOUBLE_EQ(f->grains.radius(0), 0.000871537 * 1e-2);
  o.units = "lj";
  EXPECT_THAT(error_of(test::sample("lammps/atoms_g6.lammpstrj.gz"), o),
              HasSubstr("unknown or unsupported style 'lj'"));
}

TEST(LammpsDumpReader, ManyFilesPerSeriesInNaturalOrderAndAxisRotation) {
  // Split the 5-frame gzip dump into one file per frame, named so that lexicographic order is wrong.
  std::vector<std::string> l = test::lines(test::slurp(test::sample("lammps/atoms_g6.lammpstrj.gz")));
  std::filesystem::path d = test::temp_dir("series");
  std::vector<std::filesystem::path> files;
  const std::size_t per = 9 + 500;
  for (std::size_t k = 0; k < 5; ++k) {
    std::vector<std::string> part(l.begin() + static_cast<long>(k * per), l.begin() + static_cast<long>((k + 1) * per));
    files.push_back(test::write_file(d / ("dump." + std::to_string((k + 1) * 2000) + ".txt"), test::join(part)));
  }
  std::reverse(files.begin(), files.end());
  ReaderOptions o;
  o.axial_axis = "x";  // x becomes z: (x,y,z)_new = (y,z,x)_old
  LammpsDumpSource src(files, o, DumpFlavor::lammps);
  std::vector<std::int64_t> steps;
  std::optional<Frame> first;
  while (std::optional<Frame> f = src.next()) {
    steps.push_back(f->step);
    if (!first) first = std::move(f);
  }
  EXPECT_EQ(steps, (std::vector<std::int64_t>{2000, 4000, 6000, 8000, 10000}));
  EXPECT_DOUBLE_EQ(first->grains.position(2, 0), 0.000691266);  // old x
  EXPECT_DOUBLE_EQ(first->grains.position(0, 0), 0.012751);     // old y
}

// ---- corrupted dumps: each gives file:line and no crash -----------------------------------

class LammpsDumpReaderErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    lines_ = test::lines(test::slurp(test::sample("lammps/atoms_g6.lammpstrj.gz")));
    dir_ = test::temp_dir("errors");
  }
  std::filesystem::path write(const std::vector<std::string>& l) {
    return test::write_file(dir_ / "bad.lammpstrj", test::join(l));
  }
  std::string loc(int line) const { return (dir_ / "bad.lammpstrj").string() + ":" + std::to_string(line); }
  std::vector<std::string> lines_;
  std::filesystem::path dir_;
};

TEST_F(LammpsDumpReaderErrors, CutLine) {
  std::vector<std::string> l = lines_;
  l[19] = l[19].substr(0, l[19].size() / 2);  // line 20 = atom row 11 of frame 1
  EXPECT_THAT(error_of(write(l), {}), HasSubstr(loc(20) + ": expected 15 columns, got"));
}

TEST_F(LammpsDumpReaderErrors, FileCutInsideAFrame) {
  std::vector<std::string> l(lines_.begin(), lines_.begin() + 600);  // frame 2 has 82 of 500 rows
  EXPECT_THAT(error_of(write(l), {}),
              HasSubstr(loc(600) + ": unexpected end of file: the frame of step 4000 declares 500 atoms, got 82"));
}

TEST_F(LammpsDumpReaderErrors, MissingColumn) {
  std::vector<std::string> l = lines_;
  l[8] = "ITEM: ATOMS id type y z vx vy vz fx fy fz radius omegax omegay omegaz dummy";
  EXPECT_THAT(error_of(write(l), {}), HasSubstr(loc(1) + ": ITEM: ATOMS: has some of 'x', 'y', 'z' but not all three"));
  l[8] = "ITEM: ATOMS id type q y2 z2 vx vy vz fx fy fz radius omegax omegay omegaz";
  EXPECT_THAT(error_of(write(l), {}), HasSubstr(loc(1) + ": ITEM: ATOMS: missing position columns"));
  l = lines_;
  l[8] = "ITEM: ATOMS id type x y z vx vy vz fx fy fz rad omegax omegay omegaz";
  EXPECT_THAT(error_of(write(l), {}), HasSubstr("missing column 'radius', 'diameter'"));
}

TEST_F(LammpsDumpReaderErrors, TextInANumberField) {
  std::vector<std::string> l = lines_;
  l[11] =
      "3 1 0.00397709 0.000523448 0.000167959 -1.87781e-06 4.60117e-06 9.01866e-06 abc -1.30094e-06 -6.39714e-06 "
      "0.000819478 -0.00602801 0.00210296 0.000175445";
  EXPECT_THAT(error_of(write(l), {}), HasSubstr(loc(12) + ": column 'fx': expected a number, got 'abc'"));
}

TEST_F(LammpsDumpReaderErrors, NanIsRejected) {
  std::vector<std::string> l = lines_;
  l[11] =
      "3 1 0.00397709 0.000523448 0.000167959 -1.87781e-06 4.60117e-06 9.01866e-06 nan -1.30094e-06 -6.39714e-06 "
      "0.000819478 -0.00602801 0.00210296 0.000175445";
  EXPECT_THAT(error_of(write(l), {}), HasSubstr(loc(12) + ": column 'fx': not a finite number 'nan'"));
}

TEST_F(LammpsDumpReaderErrors, HeaderThatLiesAboutTheCount) {
  std::vector<std::string> l = lines_;
  l[3] = "501";  // one more than the rows: the next frame's header arrives early
  EXPECT_THAT(error_of(write(l), {}),
              HasSubstr(loc(510) + ": the frame of step 2000 declares 501 atoms, but only 500 rows follow"));
  l[3] = "499";  // one fewer: a data row where a frame header must start
  EXPECT_THAT(error_of(write(l), {}), HasSubstr(loc(509) + ": expected 'ITEM: TIMESTEP'"));
  l[3] = "-4";
  EXPECT_THAT(error_of(write(l), {}), HasSubstr(loc(4) + ": column 'NUMBER OF ATOMS': negative count"));
}

TEST_F(LammpsDumpReaderErrors, FewerAtomsDeclaredThanRowsIsNamedBeforeTheContactsBlameThePairDump) {
  // issue 16: the pair dump names an atom the shortened frame lacks; the atom dump is the cause
  std::vector<std::string> l = lines_;
  l[3] = "400";
  ReaderOptions o;
  o.pair_files = {test::sample("lammps/contacts_2frames.local.gz")};
  EXPECT_THAT(error_of(write(l), o),
              HasSubstr(loc(410) + ": expected 'ITEM: TIMESTEP' after the 400 atoms that the frame of "
                                   "step 2000 declares (line 4), got a data row"));
}

TEST_F(LammpsDumpReaderErrors, APairDumpOfAnotherRunIsAnErrorNotSilence) {
  std::vector<std::string> c = test::lines(test::slurp(test::sample("lammps/contacts_2frames.local.gz")));
  for (std::size_t k = 0; k + 1 < c.size(); ++k)
    if (c[k] == "ITEM: TIMESTEP") c[k + 1] = std::to_string(std::stoll(c[k + 1]) + 1);  // steps no atom frame has
  ReaderOptions o;
  o.pair_files = {test::write_file(dir_ / "other.local", test::join(c))};
  EXPECT_THAT(
      error_of(test::sample("lammps/atoms_2frames.lammpstrj.gz"), o),
      HasSubstr("other.local: pair dump: no frame has the step of an atom dump frame (first local frame: step 2001)"));
  o.pair_files = {test::write_file(dir_ / "empty.local", "")};
  EXPECT_THAT(error_of(test::sample("lammps/atoms_2frames.lammpstrj.gz"), o),
              HasSubstr("empty.local: pair dump: no frame"));
}

TEST_F(LammpsDumpReaderErrors, ContactWithAnUnknownAtomAndWrongLayout) {
  std::vector<std::string> c = test::lines(test::slurp(test::sample("lammps/contacts_2frames.local.gz")));
  c[9] = "2 9999" + c[9].substr(c[9].find(' ', 2));
  ReaderOptions o;
  o.pair_files = {test::write_file(dir_ / "c.local", test::join(c))};
  EXPECT_THAT(error_of(test::sample("lammps/atoms_g6.lammpstrj.gz"), o),
              HasSubstr((dir_ / "c.local").string() +
                        ":10: column 'c_pp[2]' (id2): atom id 9999 is not in the atom dump of step 2000"));
  o.pair_columns = "id1 id2 fx fy fz";
  EXPECT_THAT(error_of(test::sample("lammps/atoms_g6.lammpstrj.gz"), o),
              HasSubstr("pair_columns: the layout 'id1 id2 fx fy fz' has 5 roles, the dump has 14 columns"));
  o.pair_columns = "id1 id2 dist fn fnx fny fnz ftx fty ftz ft rx ry bogus";
  EXPECT_THAT(error_of(test::sample("lammps/atoms_g6.lammpstrj.gz"), o), HasSubstr("unknown role 'bogus'"));
}

TEST(DumpReader, EmptyLocalFrameHasHeaderAndNoRows) {
  const std::string text =
      "ITEM: TIMESTEP\n2000\nITEM: NUMBER OF ENTRIES\n0\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
      "ITEM: ENTRIES f_tr[1] f_tr[2] \nITEM: TIMESTEP\n4000\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS pp pp pp\n"
      "0 1\n0 1\n0 1\nITEM: ENTRIES f_tr[1] f_tr[2] \n1 2\n";
  DumpReader r(std::make_unique<LineReader>(memory_bytes(text), "mem"));
  DumpFrame f;
  ASSERT_TRUE(r.next(f));
  EXPECT_EQ(f.step, 2000);
  EXPECT_TRUE(f.local);
  EXPECT_EQ(f.rows, 0u);
  EXPECT_EQ(f.columns.size(), 2u);
  ASSERT_TRUE(r.next(f));
  EXPECT_EQ(f.step, 4000);
  ASSERT_EQ(f.rows, 1u);
  EXPECT_EQ(f.at(0, 1), 2.0);
  EXPECT_EQ(f.row_location(0), "mem:19");
  EXPECT_FALSE(r.next(f));
}
