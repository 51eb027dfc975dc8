#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/units.hpp"

namespace tx {
namespace {
using ::testing::HasSubstr;

TEST(ParseQuantity, ConvertsUnitsToSi) {
  EXPECT_DOUBLE_EQ(parse_quantity("60kPa", Dim::pressure), 60e3);
  EXPECT_DOUBLE_EQ(parse_quantity(" 0.3 mm ", Dim::length), 0.3e-3);
  EXPECT_DOUBLE_EQ(parse_quantity("1.4e6 Pa", Dim::pressure), 1.4e6);
  EXPECT_DOUBLE_EQ(parse_quantity("2650 kg/m3", Dim::density), 2650);
  EXPECT_DOUBLE_EQ(parse_quantity("10 %", Dim::dimensionless), 0.1);
  EXPECT_DOUBLE_EQ(parse_quantity("2.5 kN/m", Dim::stiffness), 2500);  // contact stiffness (linear laws)
  EXPECT_DOUBLE_EQ(parse_quantity("1e6 N/m", Dim::stiffness), 1e6);
  EXPECT_THROW(parse_quantity("1e6 N", Dim::stiffness), tx::InputError);
  EXPECT_DOUBLE_EQ(parse_quantity("0.1", Dim::velocity), 0.1);  // bare number = SI
}

TEST(ParseQuantity, RejectsWrongDimensionUnknownUnitAndGarbage) {
  EXPECT_THAT(
      [] { parse_quantity("60 mm", Dim::pressure, "s.toml:3"); },
      ::testing::ThrowsMessage<InputError>(HasSubstr("s.toml:3: '60 mm': unit 'mm' is a length, expected a pressure")));
  EXPECT_THAT([] { parse_quantity("60 psi", Dim::pressure, "x"); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("unknown unit 'psi'")));
  EXPECT_THROW(parse_quantity("abc", Dim::length), InputError);
  EXPECT_THROW(parse_quantity("nan mm", Dim::length), InputError);
  EXPECT_THAT([] { parse_quantity("60", Dim::pressure, "--set", true); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("a unit of pressure is required")));
  EXPECT_EQ(parse_quantity("0", Dim::time, "--set", true), 0.0);  // 0 is 0 in every unit
  EXPECT_EQ(parse_quantity("0.5", Dim::dimensionless, "--set", true), 0.5);
}

}  // namespace
}  // namespace tx
