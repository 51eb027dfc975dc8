// Output paths (issue 16): an output never resolves to an input, a bad -o is an InputError
// before anything is written, and a failed write leaves no temporary behind.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "core/output_path.hpp"
#include "core/table.hpp"

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace tx {
namespace {

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("tx_out_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void touch(const fs::path& p) { std::ofstream(p) << "data\n"; }

TEST(OutputPath, AnOutputThatIsAnInputIsRefusedByPathLinkOrTemporary) {
  const fs::path d = temp_dir("same");
  const fs::path in = d / "x.csv";
  touch(in);
  EXPECT_THAT(
      [&] { check_not_an_input(in, {in}, "-o"); },
      ThrowsMessage<InputError>(HasSubstr("-o " + in.string() + ": is the input " + in.string() + " (the same file)")));
  fs::create_hard_link(in, d / "hard.csv");
  EXPECT_THROW(check_not_an_input(d / "hard.csv", {in}, "-o"), InputError);
  fs::create_symlink(in, d / "soft.csv");
  EXPECT_THROW(check_not_an_input(d / "soft.csv", {in}, "-o"), InputError);
  fs::create_directories(d / "sub");
  EXPECT_THROW(check_not_an_input(d / "sub" / ".." / "x.csv", {in}, "-o"), InputError);
  // the writer's temporary <out>.partial counts too
  EXPECT_NO_THROW(check_not_an_input(d / "x", {d / "x.partial"}, "-o"));  // not there: nothing to protect
  touch(d / "y.partial");
  EXPECT_THAT([&] { check_not_an_input(d / "y", {d / "y.partial"}, "-o"); },
              ThrowsMessage<InputError>(HasSubstr("its temporary")));
  // a folder input stands for its files
  EXPECT_THROW(check_not_an_input(in, {d}, "-o"), InputError);
  // distinct files pass, also when the output does not exist yet
  touch(d / "other.csv");
  EXPECT_NO_THROW(check_not_an_input(d / "other.csv", {in}, "-o"));
  EXPECT_NO_THROW(check_not_an_input(d / "new.csv", {in}, "-o"));
}

TEST(OutputPath, FileAndFolderOutputsAreCheckedBeforeWriting) {
  const fs::path d = temp_dir("kinds");
  fs::create_directories(d / "D");
  touch(d / "F");
  EXPECT_THAT([&] { check_output_file(d / "D", "-o"); }, ThrowsMessage<InputError>(HasSubstr("is a directory")));
  EXPECT_THAT([&] { check_output_file(d / "nowhere" / "a.csv", "-o"); },
              ThrowsMessage<InputError>(HasSubstr("folder " + (d / "nowhere").string() + " does not exist")));
  EXPECT_THAT([&] { check_output_file("/dev/null", "-o"); },
              ThrowsMessage<InputError>(HasSubstr("not a regular file")));
  EXPECT_NO_THROW(check_output_file(d / "F", "-o"));
  EXPECT_THAT([&] { check_output_dir(d / "F", "-o"); },
              ThrowsMessage<InputError>(HasSubstr("exists and is not a folder")));
  EXPECT_NO_THROW(check_output_dir(d / "D", "-o"));
  EXPECT_NO_THROW(check_output_dir(d / "new" / "deeper", "-o"));  // created later from an existing parent
}

TEST(OutputPath, ACsvOntoADirectoryFailsAsBadInputAndLeavesNoTemporary) {
  const fs::path d = temp_dir("csv");
  fs::create_directories(d / "D");
  Table t;
  t.add("x", "1").values = {1, 2};
  EXPECT_THAT([&] { t.write_csv(d / "D"); }, ThrowsMessage<InputError>(HasSubstr("is a directory")));
  EXPECT_FALSE(fs::exists(d / "D.partial"));
  EXPECT_THAT([&] { Table::read_csv(d / "missing.csv"); }, ThrowsMessage<InputError>(HasSubstr("no such file")));
}

}  // namespace
}  // namespace tx
