#pragma once
/// \file Streaming reader of a delimited table with a header line of column names (YADE
/// exports, the generic CSV layout). Lines starting with '#' and blank lines are skipped.
/// Header names may carry a unit in brackets, "x [mm]" (split off into unit()).
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/line_reader.hpp"

namespace tx::readers {

class CsvTable {
 public:
  explicit CsvTable(const std::filesystem::path& path, char sep = ',');
  CsvTable(std::unique_ptr<LineReader> in, char sep = ',');
  /// Index of a column (name without unit), -1 if absent.
  int column(std::string_view name) const;
  /// Index of a required column; throws InputError("file:1", "missing column 'x' (<why>)").
  int require(std::string_view name, std::string_view why = "") const;
  const std::vector<std::string>& names() const { return names_; }
  /// Unit text of column k ("" if none).
  const std::string& unit(int k) const { return units_[static_cast<std::size_t>(k)]; }
  /// Reads the next data row; false at the end. Checks the field count.
  bool next();
  /// Field k of the current row, parsed (errors name the column and line).
  double number(int k) const;
  std::int64_t integer(int k) const;
  std::string_view text(int k) const { return fields_[static_cast<std::size_t>(k)]; }
  std::string location() const { return in_->location(); }
  const std::string& file() const { return in_->name(); }
  std::uint64_t bytes() const { return in_->bytes(); }

 private:
  void read_header();
  std::unique_ptr<LineReader> in_;
  char sep_;
  std::vector<std::string> names_, units_;
  std::vector<std::string_view> fields_;
};

}  // namespace tx::readers
