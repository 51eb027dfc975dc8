#include "readers/registry.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/run_io.hpp"
#include "readers_test_util.hpp"

using namespace tx;
using namespace tx::readers;
using ::testing::HasSubstr;

TEST(ReaderRegistry, SniffsEveryRegisteredFormatFromItsFixture) {
  // Every registered format has a fixture in sample_data/readers (a new format without one fails).
  const std::map<std::string, std::filesystem::path> fixture{
      {"lammps_export", test::sample("lammps_export")},
      {"lammps_dump", test::sample("lammps/atoms_g6.lammpstrj.gz")},
      {"liggghts_dump", test::sample("liggghts/atoms.liggghts.gz")},
      {"yade_csv", test::sample("yade/membrane_linear_N1000")},
      {"generic_csv", test::sample("generic")},
      {"triaxkit_run", test::sample("../sample_run.h5")},
  };
  std::vector<FormatInfo> known = known_formats();
  ASSERT_EQ(known.size(), fixture.size());
  for (const FormatInfo& f : known) {
    auto it = fixture.find(std::string(f.name));
    ASSERT_NE(it, fixture.end()) << "no fixture for format " << f.name;
    EXPECT_EQ(sniff_format(it->second), f.name);
  }
  EXPECT_EQ(sniff_format(test::sample("lammps/atoms_2frames.lammpstrj.gz")), "lammps_dump");
  EXPECT_EQ(sniff_format(test::sample("yade/membrane_linear_N1000/iso_particles.csv.gz")), "yade_csv");
  EXPECT_EQ(sniff_format(test::sample("generic/grains.csv")), "generic_csv");
}

TEST(ReaderRegistry, UnknownFormatsListTheKnownOnes) {
  try {
    open({test::sample("lammps/stress.txt")});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("stress.txt: cannot tell the format"));
    EXPECT_THAT(e.what(), HasSubstr("known formats: lammps_export, lammps_dump, liggghts_dump, yade_csv, generic_csv"));
  }
  ReaderOptions o;
  o.format = "pfc_ball";
  try {
    open({test::sample("generic")}, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown format 'pfc_ball' (known formats: lammps_export, lammps_dump"));
  }
  EXPECT_THROW(open({test::sample("lammps/no_such_file")}), InputError);
}

TEST(ReaderRegistry, TheTriaxkitRunIsAFormatLikeTheOthers) {
  // issue 17: sniffed, or named with format=, it opens as core's RunReader would (same frames).
  const std::filesystem::path run = test::sample("../sample_run.h5");
  RunReader direct(run);
  for (const std::string fmt : {"", "triaxkit_run"}) {
    ReaderOptions o;
    o.format = fmt;
    std::unique_ptr<FrameSource> s = open({run}, o);
    EXPECT_EQ(s->meta().name, direct.meta().name) << fmt;
    std::size_t k = 0;
    while (std::optional<Frame> f = s->next()) {
      const Frame g = direct.frame(k++);
      EXPECT_EQ(f->step, g.step);
      EXPECT_EQ(f->grains.position, g.grains.position);
    }
    EXPECT_EQ(k, direct.frame_count()) << fmt;
  }
  try {
    open({run, run});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("a triaxkit run is read on its own"));
  }
  // Another format named for a run file is that format's reader (and its error).
  ReaderOptions lammps;
  lammps.format = "lammps_dump";
  EXPECT_THROW(open({run}, lammps)->next(), InputError);
}

TEST(ReaderRegistry, OpenWithExplicitFormatAndProvenance) {
  ReaderOptions o;
  o.format = "liggghts_dump";
  o.pair_files = {test::sample("liggghts/pairs.local.gz")};
  o.timestep = 2e-7;
  std::unique_ptr<FrameSource> s = open({test::sample("liggghts/atoms.liggghts.gz")}, o);
  EXPECT_EQ(s->meta().producer, "liggghts");
  EXPECT_DOUBLE_EQ(s->meta().timestep, 2e-7);
  EXPECT_EQ(s->meta().provenance.at("timestep_s"), "2e-07");
  EXPECT_EQ(s->meta().provenance.at("box_first_frame_m"), "-0.0062 0.0062 -0.0062 0.0062 -0.001 0.027");
  EXPECT_THAT(s->meta().provenance.at("pair_files"), HasSubstr("pairs.local.gz"));
  std::optional<Frame> f = s->next();
  ASSERT_TRUE(f);
  EXPECT_DOUBLE_EQ(f->time, 76000 * 2e-7);
  EXPECT_FALSE(f->has(ForceGroup::platen_grain));  // no wall files given: no group (1)
}

TEST(ReaderRegistry, ConvertStreamsFramesIntoTheRunFormat) {
  std::filesystem::path d = test::temp_dir("convert");
  ReaderOptions o;
  o.pair_files = {test::sample("lammps/contacts_2frames.local.gz")};
  std::unique_ptr<FrameSource> s = open({test::sample("lammps/atoms_2frames.lammpstrj.gz")}, o);
  EXPECT_EQ(convert(*s, d / "run.h5"), 2u);
  RunReader r(d / "run.h5");
  EXPECT_EQ(r.frame_count(), 2u);
  EXPECT_EQ(r.meta().producer, "lammps");
  EXPECT_EQ(r.meta().provenance.at("box_flags"), "pp pp pp");
  Frame f = r.frame(1);
  EXPECT_EQ(f.step, 4000);
  EXPECT_EQ(f.grains.size(), 500u);
  ASSERT_TRUE(f.has(ForceGroup::grain_grain));
  EXPECT_EQ(f.groups.at(ForceGroup::grain_grain).size(), 1308u);
  EXPECT_FALSE(f.has(ForceGroup::platen_grain));
  // The converted run gives the same stress as the direct read.
  std::unique_ptr<FrameSource> direct = open({test::sample("lammps/atoms_2frames.lammpstrj.gz")}, o);
  direct->next();
  Frame g = *direct->next();
  EXPECT_LT(test::rel_err(test::pair_sum(f.groups.at(ForceGroup::grain_grain)),
                          test::pair_sum(g.groups.at(ForceGroup::grain_grain))),
            1e-15);
}

TEST(ReaderRegistry, ConvertsYadeMembraneWithAllSixGroups) {
  std::filesystem::path d = test::temp_dir("convert_yade");
  std::unique_ptr<FrameSource> s = open({test::sample("yade/membrane_linear_N1000")});
  EXPECT_EQ(convert(*s, d / "run.h5"), 1u);
  RunReader r(d / "run.h5");
  Frame f = r.frame(0);
  for (ForceGroup g : kAllGroups) EXPECT_TRUE(f.has(g)) << static_cast<int>(g);
  ASSERT_TRUE(f.membrane);
  EXPECT_EQ(f.membrane->bonds.cols(), 888);
}

TEST(ReaderRegistry, ConvertsTheLiggghtsCellWithWallGroupsAndValidFrames) {
  std::filesystem::path d = test::temp_dir("convert_lig");
  ReaderOptions o;
  o.pair_files = {test::sample("liggghts/pairs.local.gz")};
  o.wall_files = {test::sample("liggghts/walls.local.gz")};
  o.wall_normal_force_only = true;
  std::unique_ptr<FrameSource> s = open({test::sample("liggghts/atoms.liggghts.gz")}, o);
  EXPECT_EQ(convert(*s, d / "cell.h5"), 5u);
  RunReader r(d / "cell.h5");
  Frame f = r.frame(4);
  EXPECT_EQ(f.step, 84000);
  EXPECT_EQ(f.groups.size(), 3u);  // (1) platens, (2) lateral mesh, (3) pairs; nothing else
  EXPECT_EQ(f.groups.at(ForceGroup::platen_grain).size() + f.groups.at(ForceGroup::membrane_grain).size(), 250u);
  EXPECT_EQ(r.meta().provenance.at("wall_force"), "normal part only");
  // Force of the grains on the top platen as LIGGGHTS printed it (walls.txt, step 84000).
  Eigen::Vector3d top = Eigen::Vector3d::Zero();
  const ForceSet& p = f.groups.at(ForceGroup::platen_grain);
  for (std::size_t k = 0; k < p.size(); ++k)
    if (p.other[k] == 1) top -= p.force.col(static_cast<Eigen::Index>(k));
  EXPECT_NEAR(top.z(), 18.6226930716343, 2e-5 * 18.62);
}

TEST(ReaderRegistry, LammpsExportFolderGivesBoundaryAndWallForcesPerFrame) {
  // issue 21: the export's LAMMPS run read back; the wall force of group (2) over 2 pi R H is the
  // servo's p (60 kPa) to the servo's tolerance, R and the platens come from the servo atoms
  std::unique_ptr<FrameSource> s = open({test::sample("lammps_export")});
  EXPECT_EQ(s->meta().producer, "lammps");
  EXPECT_EQ(s->meta().lateral_boundary, "rigid_servo_cylinder");
  EXPECT_DOUBLE_EQ(s->meta().confining_pressure, 60e3);
  int frames = 0;
  while (std::optional<Frame> f = s->next()) {
    ++frames;
    EXPECT_EQ(f->stage, Stage::shear);
    ASSERT_TRUE(f->platens);
    const double h = f->platens->top_z - f->platens->bottom_z, r = f->scalars.at("wall_radius");
    EXPECT_GT(h, 0.0139);
    EXPECT_LT(h, 0.0142);
    EXPECT_NEAR(r, 3.8e-3, 0.05e-3);
    const ForceSet* g2 = f->group(ForceGroup::membrane_grain);
    ASSERT_TRUE(g2);
    ASSERT_GT(g2->size(), 10u);
    double radial = 0;
    for (std::size_t k = 0; k < g2->size(); ++k) {
      const Eigen::Vector3d x = f->grains.position.col(g2->body[k]), fk = g2->force.col(static_cast<Eigen::Index>(k));
      radial -= (fk[0] * x[0] + fk[1] * x[1]) / std::hypot(x[0], x[1]);  // the grains push outwards
    }
    EXPECT_NEAR(radial / (2 * M_PI * r * h), 60e3, 0.03 * 60e3);
    EXPECT_EQ(f->grains.position.cols(), 150);
  }
  EXPECT_EQ(frames, 2);
}
