#pragma once
/// \file A column table of per-frame results with units in the header (analysis output).
/// A value that was not measured (an absent force group) is NaN in memory, an empty field in
/// CSV and NaN in HDF5 (a column absent in every row is listed in the "absent" attribute).
#include <filesystem>
#include <deque>
#include <string>
#include <vector>

namespace tx {

struct Column {
  std::string name;  ///< snake_case, e.g. "sigma_zz_platen"
  std::string unit;  ///< "Pa", "1", "m3", ...
  std::vector<double> values;
};

class Table {
 public:
  /// Adds a column (all columns must end with the same length). The reference stays valid
  /// while further columns are added (deque storage).
  Column& add(std::string name, std::string unit);
  Column* find(const std::string& name);
  const Column* find(const std::string& name) const;
  const std::deque<Column>& columns() const { return columns_; }
  std::deque<Column>& columns() { return columns_; }
  std::size_t rows() const { return columns_.empty() ? 0 : columns_.front().values.size(); }
  /// CSV with header "name [unit]"; NaN written as an empty field. Written to a temporary
  /// name and renamed, so an existing file is never half-overwritten.
  void write_csv(const std::filesystem::path& path) const;
  /// Reads a CSV written by write_csv (header "name [unit]", empty field = NaN).
  static Table read_csv(const std::filesystem::path& path);

 private:
  std::deque<Column> columns_;
};

}  // namespace tx
