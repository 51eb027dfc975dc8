// Issue 17 (data seams): an analysis writes its table beside the run; the run file is rewritten
// only on --store, and whatever reads the stored table finds it beside the run, or inside an
// old run that holds it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "cli/source.hpp"
#include "core/error.hpp"
#include "core/run_io.hpp"
#include "core/table.hpp"
#include "tests/support/process.hpp"

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

namespace tx::cli {
namespace {

const fs::path kSampleRun = fs::path(TX_SOURCE_DIR) / "sample_data/sample_run.h5";

/// FNV-1a 64 of a file's bytes (the corpus runner's checksum).
std::uint64_t checksum(const fs::path& p) {
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : test::slurp(p)) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return h;
}

TEST(AnalyzeBesideTheRun, TheRunFileIsNotRewrittenAndTheTableGoesBesideIt) {
  const fs::path d = test::temp_dir("tx_analyze_", "beside");
  fs::copy_file(kSampleRun, d / "run.h5");
  const std::uint64_t before = checksum(d / "run.h5");
  const auto mtime = fs::last_write_time(d / "run.h5");
  const test::Result r = test::run_cli("analyze run.h5", d);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(checksum(d / "run.h5"), before);
  EXPECT_EQ(fs::last_write_time(d / "run.h5"), mtime);
  EXPECT_THAT(r.err, Not(HasSubstr("also stored")));
  ASSERT_TRUE(fs::exists(d / "run_analysis.csv"));
  EXPECT_THROW(read_analysis_table(d / "run.h5", "decomposition"), InputError);  // nothing inside
  // What plot reads: the CSV beside the run, row for row.
  const Table csv = Table::read_csv(d / "run_analysis.csv");
  const std::optional<Table> found = stored_analysis(d / "run.h5", 4);
  ASSERT_TRUE(found);
  ASSERT_EQ(found->rows(), 4u);
  EXPECT_EQ(found->find("q_meas")->values, csv.find("q_meas")->values);
  // A CSV with another number of rows is not this run's table.
  EXPECT_FALSE(stored_analysis(d / "run.h5", 5));
}

TEST(AnalyzeBesideTheRun, StoreWritesIntoTheRunOnlyWhenAsked) {
  const fs::path d = test::temp_dir("tx_analyze_", "store");
  fs::copy_file(kSampleRun, d / "run.h5");
  const std::uint64_t before = checksum(d / "run.h5");
  const test::Result r = test::run_cli("analyze run.h5 --store -o a.csv", d);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(checksum(d / "run.h5"), before);
  EXPECT_THAT(r.err, HasSubstr("also stored in run.h5:/analysis/decomposition"));
  const Table stored = read_analysis_table(d / "run.h5", "decomposition");
  const Table csv = Table::read_csv(d / "a.csv");
  EXPECT_EQ(stored.find("q_int")->values, csv.find("q_int")->values);
  // --store asks for something only a run file can do; both switches at once is a mistake.
  test::Result bad = test::run_cli("analyze run.h5 --store --no-store", d);
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("error: --store: give --store or --no-store, not both"));
  bad = test::run_cli("analyze a.csv --store", d);
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("error: --store: only a triaxkit HDF5 run can hold the analysis table"));
}

TEST(AnalyzeBesideTheRun, AnOldRunWithTheTableInsideStillReads) {
  const fs::path d = test::temp_dir("tx_analyze_", "old");
  fs::copy_file(kSampleRun, d / "old.h5");
  // The table as analyze left it inside a run before it moved beside the run.
  Table t;
  t.add("step", "1").values = {0, 1, 2, 3};
  t.add("q_meas", "Pa").values = {0, 20e3, 40e3, 60e3};
  write_analysis_table(d / "old.h5", "decomposition", t);
  std::optional<Table> found = stored_analysis(d / "old.h5", 4);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->find("q_meas")->values, t.find("q_meas")->values);
  // A CSV beside it that is older than the run (an earlier run of the same name) is not used.
  const test::Result r = test::run_cli("analyze old.h5", d);
  ASSERT_EQ(r.code, 0) << r.err;
  fs::last_write_time(d / "old_analysis.csv", fs::last_write_time(d / "old.h5") - std::chrono::hours(1));
  found = stored_analysis(d / "old.h5", 4);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->columns().size(), 2u);  // the table inside, not the CSV's ~150 columns
  // Fresh again: the CSV beside wins (it is the latest analysis).
  fs::last_write_time(d / "old_analysis.csv", fs::last_write_time(d / "old.h5") + std::chrono::hours(1));
  found = stored_analysis(d / "old.h5", 4);
  ASSERT_TRUE(found);
  EXPECT_GT(found->columns().size(), 100u);
}

}  // namespace
}  // namespace tx::cli
