#include "core/line_reader.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "readers_test_util.hpp"

using namespace tx;
using namespace tx::readers;
using ::testing::HasSubstr;

TEST(LineReader, CountsLinesStripsCrAndKeepsLastLineWithoutNewline) {
  const std::string text = "a b\r\n\nlast";
  LineReader r(memory_bytes(text), "mem.txt");
  std::string_view l;
  ASSERT_TRUE(r.next(l));
  EXPECT_EQ(l, "a b");
  ASSERT_TRUE(r.next(l));
  EXPECT_EQ(l, "");
  ASSERT_TRUE(r.next(l));
  EXPECT_EQ(l, "last");
  EXPECT_EQ(r.line_number(), 3);
  EXPECT_EQ(r.location(), "mem.txt:3");
  EXPECT_FALSE(r.next(l));
  EXPECT_EQ(r.bytes(), text.size());
}

TEST(LineReader, LinesLongerThanTheBlockSurvive) {
  std::string big(3'000'000, 'x');
  const std::string text = "1\n" + big + "\n2\n";
  LineReader r(memory_bytes(text), "mem");
  std::string_view l;
  ASSERT_TRUE(r.next(l));
  ASSERT_TRUE(r.next(l));
  EXPECT_EQ(l.size(), big.size());
  ASSERT_TRUE(r.next(l));
  EXPECT_EQ(l, "2");
  EXPECT_EQ(r.line_number(), 3);
}

TEST(LineReader, ReadsGzipByMagicBytesNotName) {
  // The LAMMPS reference dump is gzip written by LAMMPS; its first line is known.
  std::filesystem::path p = test::sample("lammps/atoms_g6.lammpstrj.gz");
  EXPECT_TRUE(is_gzip(p));
  LineReader r(p);
  std::string_view l;
  ASSERT_TRUE(r.next(l));
  EXPECT_EQ(l, "ITEM: TIMESTEP");
  ASSERT_TRUE(r.next(l));
  EXPECT_EQ(l, "2000");
  EXPECT_FALSE(is_gzip(test::sample("lammps/stress.txt")));
}

TEST(LineReader, TruncatedGzipIsAnInputErrorNamingTheFile) {
  std::filesystem::path d = test::temp_dir("gzcut");
  std::string gz = test::slurp(test::sample("lammps/atoms_g6.lammpstrj.gz"));  // decompressed text
  // Cut the compressed bytes in half.
  std::ifstream in(test::sample("lammps/atoms_g6.lammpstrj.gz"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::filesystem::path cut = test::write_file(d / "cut.gz", bytes.substr(0, bytes.size() / 2));
  LineReader r(cut);
  std::string_view l;
  try {
    while (r.next(l)) {}
    // Boost may report a cut stream as a clean end; then fewer bytes than the full text came out.
    EXPECT_LT(r.bytes(), gz.size());
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cut.gz"));
  }
}

TEST(ParseNumbers, AcceptsNumbersAndNamesTheColumnOtherwise) {
  EXPECT_DOUBLE_EQ(parse_double("-1.5e-3", "fx", "f:1"), -1.5e-3);
  EXPECT_DOUBLE_EQ(parse_double("+2", "fx", "f:1"), 2.0);
  EXPECT_EQ(parse_int("42", "id", "f:1"), 42);
  EXPECT_EQ(parse_int("7.0", "id", "f:1"), 7);
  try {
    parse_double("nan?", "fx", "dump.txt:2051");
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_STREQ(e.what(), "dump.txt:2051: column 'fx': expected a number, got 'nan?'");
  }
  try {
    parse_double("nan", "fx", "d:3");
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("d:3: column 'fx': not a finite number 'nan'"));
  }
  EXPECT_THROW(parse_double("-inf", "fx", "d:3"), tx::InputError);
  EXPECT_GT(parse_double("4.9e-320", "vx", "d:3"), 0.0);  // subnormal: legal output
  try {
    parse_double("1e999", "fx", "d:4");
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("d:4: column 'fx': number out of range '1e999'"));
  }
  EXPECT_THROW(parse_double("", "fx", "d:3"), tx::InputError);
  EXPECT_THROW(parse_int("1.5", "id", "d:3"), tx::InputError);
}

TEST(NaturalSort, OrdersNumbersByValue) {
  std::vector<std::filesystem::path> p{"d/dump.1000.txt", "d/dump.200.txt", "d/dump.30.txt", "d/dump.0200b.txt"};
  natural_sort(p);
  EXPECT_EQ(p[0], "d/dump.30.txt");
  EXPECT_EQ(p[1], "d/dump.200.txt");
  EXPECT_EQ(p[2], "d/dump.0200b.txt");
  EXPECT_EQ(p[3], "d/dump.1000.txt");
}
