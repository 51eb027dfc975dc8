#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "core/table.hpp"

namespace tx {
namespace {

TEST(Table, CsvRoundTripKeepsAbsentValuesEmpty) {
  const auto p = std::filesystem::temp_directory_path() / ("tx_table_" + std::to_string(::getpid()) + ".csv");
  Table t;
  t.add("eps_a", "1").values = {0.0, 0.1, 0.2};
  t.add("q_int", "Pa").values = {1.0 / 3.0, std::nan(""), -2.5e5};
  t.write_csv(p);
  std::ifstream in(p);
  std::string header, row1, row2;
  std::getline(in, header);
  std::getline(in, row1);
  std::getline(in, row2);
  EXPECT_EQ(header, "eps_a [1],q_int [Pa]");
  EXPECT_EQ(row2, "0.1,");  // absent is an empty field, not 0
  const Table u = Table::read_csv(p);
  EXPECT_EQ(u.find("q_int")->values[0], 1.0 / 3.0);  // shortest round-trip text is exact
  EXPECT_TRUE(std::isnan(u.find("q_int")->values[1]));
  EXPECT_EQ(u.find("q_int")->unit, "Pa");
}

TEST(Table, MalformedCsvNamesLineAndColumn) {
  const auto p = std::filesystem::temp_directory_path() / ("tx_table_bad_" + std::to_string(::getpid()) + ".csv");
  std::ofstream(p) << "a [1],b [Pa]\n1,2\n3,x4\n";
  EXPECT_THAT([&] { Table::read_csv(p); }, ::testing::ThrowsMessage<InputError>(::testing::HasSubstr(
                                               p.string() + ":3: column 'b': expected a number, got 'x4'")));
}

}  // namespace
}  // namespace tx
