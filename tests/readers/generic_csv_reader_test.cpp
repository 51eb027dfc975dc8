// The generic CSV layout (docs/generic-csv.md), with a two-grain fixture whose Love-Weber
// stress is known in closed form.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "readers/generic_csv_reader.hpp"
#include "readers_test_util.hpp"

using namespace tx;
using namespace tx::readers;
using ::testing::HasSubstr;

namespace {
std::string error_of(const std::string& grains, const std::string& contacts, ReaderOptions o = {}) {
  try {
    GenericCsvSource src(
        std::make_unique<LineReader>(memory_bytes(grains), "grains.csv"),
        contacts.empty() ? nullptr : std::make_unique<LineReader>(memory_bytes(contacts), "contacts.csv"), o);
    while (src.next()) {}
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(GenericCsvReader, ConvertsHeaderUnitsAndGivesTheClosedFormStress) {
  GenericCsvSource src({test::sample("generic")}, {});
  std::optional<Frame> f = src.next();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->step, 100);
  EXPECT_DOUBLE_EQ(f->time, 1e-4);
  ASSERT_EQ(f->grains.size(), 2u);
  EXPECT_DOUBLE_EQ(f->grains.position(0, 1), 1.9e-3);
  EXPECT_DOUBLE_EQ(f->grains.radius(0), 1e-3);
  EXPECT_DOUBLE_EQ(f->grains.mass(0), 1.11e-5);
  const ForceSet& c = f->groups.at(ForceGroup::grain_grain);
  ASSERT_EQ(c.size(), 1u);
  // Branch computed from the centres: x_20 - x_10 = +1.9 mm; f on 10 = -10 N along x.
  Eigen::Matrix3d s = test::pair_sum(c);
  EXPECT_DOUBLE_EQ(s(0, 0), -10 * 1.9e-3);
  EXPECT_DOUBLE_EQ(s.cwiseAbs().sum(), 10 * 1.9e-3);
  const ForceSet& p = f->groups.at(ForceGroup::platen_grain);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p.other[0], 0);
  EXPECT_EQ(p.body[1], 1);  // grain index of id 20
  EXPECT_EQ(p.branch.cols(), 0);
  std::optional<Frame> g = src.next();
  ASSERT_TRUE(g);
  EXPECT_EQ(g->step, 200);
  EXPECT_DOUBLE_EQ(g->grains.velocity(0, 0), 5e-3);
  EXPECT_DOUBLE_EQ(test::pair_sum(g->groups.at(ForceGroup::grain_grain))(0, 0), -20 * 1.8e-3);
  // No group (1) rows in step 200: the group is absent there (groups appear where rows exist).
  EXPECT_FALSE(g->has(ForceGroup::platen_grain));
  EXPECT_FALSE(src.next());
}

TEST(GenericCsvReader, LengthUnitAppliesToColumnsWithoutUnits) {
  ReaderOptions o;
  o.length_unit = 1e-3;
  GenericCsvSource src(std::make_unique<LineReader>(memory_bytes("step,id,x,y,z,radius\n1,1,2,3,4,0.5\n"), "g.csv"),
                       nullptr, o);
  std::optional<Frame> f = src.next();
  EXPECT_DOUBLE_EQ(f->grains.position(2, 0), 4e-3);
  EXPECT_DOUBLE_EQ(f->grains.radius(0), 5e-4);
  EXPECT_TRUE(f->groups.empty());  // no contacts file: no groups
  EXPECT_FALSE(f->grain_resultant);
}

TEST(GenericCsvReader, ErrorsNameLineAndColumn) {
  const std::string head = "step,id,x,y,z,radius\n";
  EXPECT_THAT(error_of(head + "1,1,0,0,0,1\n1,2,0,0,zz,1\n", ""),
              HasSubstr("grains.csv:3: column 'z': expected a number, got 'zz'"));
  EXPECT_THAT(error_of(head + "1,1,0,0,0,1\n1,2,0,0\n", ""),
              HasSubstr("grains.csv:3: expected 6 fields, got 4 (line cut?)"));
  EXPECT_THAT(error_of(head + "2,1,0,0,0,1\n1,2,0,0,0,1\n", ""), HasSubstr("grains.csv:3: column 'step': 1 after 2"));
  EXPECT_THAT(error_of("step,id,x,y,radius\n", ""),
              HasSubstr("grains.csv:1: header: columns 'x', 'y', 'z' must all be present"));
  EXPECT_THAT(error_of("step,id,x [furlong],y,z,radius\n1,1,0,0,0,1\n", ""), HasSubstr("column 'x'"));
  EXPECT_THAT(error_of(head + "1,1,0,0,0,-1\n", ""), HasSubstr("grains.csv:2: column 'radius': must be > 0"));
  const std::string chead = "step,group,body,other,fx,fy,fz,px,py,pz\n";
  EXPECT_THAT(error_of(head + "1,1,0,0,0,1\n", chead + "1,3,1,7,0,0,0,0,0,0\n"),
              HasSubstr("contacts.csv:2: column 'other': grain 7 not in step 1"));
  EXPECT_THAT(error_of(head + "1,1,0,0,0,1\n", chead + "1,9,1,0,0,0,0,0,0,0\n"),
              HasSubstr("contacts.csv:2: column 'group'"));
  EXPECT_THAT(error_of(head + "1,1,0,0,0,1\n1,2,1,0,0,1\n", chead + "1,3,2,2,0,0,0,0,0,0\n"),
              HasSubstr("contacts.csv:2: column 'other': contact of grain 2 with itself"));
  EXPECT_THAT(error_of(head + "1,1,0,0,0,1\n", chead + "1,1,1,5,0,0,0,0,0,0\n"),
              HasSubstr("platen must be 0 (bottom) or 1 (top)"));
  EXPECT_THAT(error_of(head + "1,1,0,0,0,1\n", chead + "1,1,1,0,0,0,nan,0,0,0\n"),
              HasSubstr("contacts.csv:2: column 'fz': not a finite number"));
}
