// scripts/check-size (issue 17, part 4): files over 800 lines and function bodies over 100 lines fail
// the check; braces in comments, strings and literals do not confuse its scan.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/process.hpp"

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

const fs::path kScript = fs::path(TX_SOURCE_DIR) / "scripts/check-size";

struct Checked {
  int code = -1;
  std::string out;
};

// Writes `text` to dir/name and runs the script on that one file.
Checked check(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path file = dir / name, out = dir / (name + ".out");
  std::ofstream(file) << text;
  const std::string cmd = kScript.string() + " " + file.string() + " >" + out.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, tx::test::slurp(out)};
}

// A function `head {` ... `}` spanning `lines` lines, both brace lines included; `filler` is the body line.
std::string function_text(const std::string& head, int lines, const std::string& filler = "  x += 1;") {
  std::string s = head + " {\n";
  for (int i = 0; i < lines - 2; ++i) s += filler + "\n";
  return s + "}\n";
}

TEST(SizeCheck, AFunctionOfOneHundredLinesPassesAndOneMoreFails) {
  const fs::path d = tx::test::temp_dir("tx_size_", "limit");
  Checked ok = check(d, "ok.cpp", "int x = 0;\n" + function_text("void at_limit()", 100));
  EXPECT_EQ(ok.code, 0) << ok.out;
  Checked bad = check(d, "bad.cpp", "int x = 0;\n" + function_text("void too_long()", 101));
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_THAT(bad.out, HasSubstr("bad.cpp:2: function too_long is 101 lines (limit 100)"));
}

TEST(SizeCheck, AFileOverEightHundredLinesFails) {
  const fs::path d = tx::test::temp_dir("tx_size_", "file");
  std::string text;
  for (int i = 0; i < 200; ++i) text += function_text("int f" + std::to_string(i) + "(int x)", 4);  // 800 lines
  Checked ok = check(d, "ok.cpp", text);
  EXPECT_EQ(ok.code, 0) << ok.out;
  Checked bad = check(d, "bad.cpp", text + "// one line more\n");
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_THAT(bad.out, HasSubstr("bad.cpp: 801 lines (limit 800)"));
}

TEST(SizeCheck, BracesInCommentsStringsAndLiteralsAreSkipped) {
  const fs::path d = tx::test::temp_dir("tx_size_", "literals");
  // each line closes braces the scan must not count; a confused scan ends the function early
  const std::string tricky =
      "  s += \"}}\"; c = '}'; n = 1'000; /* } */ r = R\"x( } \" )x\"; s += u8\"\\\"}\"; c = '\\''; // }";
  Checked bad = check(d, "tricky.cpp", function_text("int tricky(std::string s, char c, int n)", 101, tricky));
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_THAT(bad.out, HasSubstr("function tricky is 101 lines"));
  Checked ok = check(d, "tricky_ok.cpp", function_text("int tricky(std::string s, char c, int n)", 100, tricky));
  EXPECT_EQ(ok.code, 0) << ok.out;
  // a preprocessor line with a brace, and a raw string spanning lines
  Checked multi =
      check(d, "multi.cpp", "#define OPEN {\n" + function_text("void raw()", 101, "  s = R\"(\n}\n)\";") + "\n");
  EXPECT_EQ(multi.code, 1) << multi.out;
  EXPECT_THAT(multi.out, HasSubstr("multi.cpp:2: function raw is "));
}

TEST(SizeCheck, MembersConstructorsAndTestsAreNamedAndInitializersAreNotFunctions) {
  const fs::path d = tx::test::temp_dir("tx_size_", "names");
  const std::string text = "namespace a {\nstruct Outer::Inner : Base {\n  int y_ = 0;\n" +
                           function_text("  Inner(int y) : Base{y}, y_(y), v_{1, 2}", 101) +
                           function_text("  int get() const", 101) + "};\n}  // namespace a\n" +
                           function_text("TEST(Suite, Name)", 101) +
                           function_text("auto Widget::area() const -> double", 101) +
                           function_text("const std::vector<int> kTable =", 150, "  1, 2, 3,") + ";\n";
  Checked r = check(d, "names.cpp", text);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_THAT(r.out, HasSubstr("function Outer::Inner::Inner is 101 lines"));
  EXPECT_THAT(r.out, HasSubstr("function Outer::Inner::get is 101 lines"));
  EXPECT_THAT(r.out, HasSubstr("function TEST(Suite, Name) is 101 lines"));
  EXPECT_THAT(r.out, HasSubstr("function Widget::area is 101 lines"));
  EXPECT_THAT(r.out, Not(HasSubstr("kTable")));
  EXPECT_THAT(r.out, HasSubstr("4 over the limits"));
}

}  // namespace
