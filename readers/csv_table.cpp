#include "readers/csv_table.hpp"

#include "core/error.hpp"

namespace tx::readers {

CsvTable::CsvTable(const std::filesystem::path& path, char sep) : CsvTable(std::make_unique<LineReader>(path), sep) {}

CsvTable::CsvTable(std::unique_ptr<LineReader> in, char sep) : in_(std::move(in)), sep_(sep) { read_header(); }

void CsvTable::read_header() {
  std::string_view line;
  for (;;) {
    if (!in_->next(line)) throw InputError(in_->location(), "empty table: no header line");
    std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    break;
  }
  split_char(line, sep_, fields_);
  for (std::string_view f : fields_) {
    std::string_view name = f, unit;
    std::size_t b = f.find('[');
    if (b != std::string_view::npos) {
      std::size_t e = f.find(']', b);
      if (e == std::string_view::npos)
        throw InputError(in_->location(), "header: unclosed '[' in column '" + std::string(f) + "'");
      unit = trim(f.substr(b + 1, e - b - 1));
      name = trim(f.substr(0, b));
    }
    if (name.empty()) throw InputError(in_->location(), "header: empty column name");
    if (column(name) >= 0)
      throw InputError(in_->location(), "header: column '" + std::string(name) + "' appears twice");
    names_.emplace_back(name);
    units_.emplace_back(unit);
  }
}

int CsvTable::column(std::string_view name) const {
  for (std::size_t k = 0; k < names_.size(); ++k)
    if (names_[k] == name) return static_cast<int>(k);
  return -1;
}

int CsvTable::require(std::string_view name, std::string_view why) const {
  int k = column(name);
  if (k < 0)
    throw InputError(in_->name() + ":1",
                     "missing column '" + std::string(name) + "'" + (why.empty() ? "" : " (" + std::string(why) + ")"));
  return k;
}

bool CsvTable::next() {
  std::string_view line;
  for (;;) {
    if (!in_->next(line)) return false;
    std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    break;
  }
  split_char(line, sep_, fields_);
  if (fields_.size() != names_.size())
    throw InputError(in_->location(), "expected " + std::to_string(names_.size()) + " fields, got " +
                                          std::to_string(fields_.size()) +
                                          (fields_.size() < names_.size() ? " (line cut?)" : ""));
  return true;
}

double CsvTable::number(int k) const {
  double v;
  if (try_parse_double(fields_[static_cast<std::size_t>(k)], v)) return v;
  return parse_double(fields_[static_cast<std::size_t>(k)], names_[static_cast<std::size_t>(k)], in_->location());
}

std::int64_t CsvTable::integer(int k) const {
  return parse_int(fields_[static_cast<std::size_t>(k)], names_[static_cast<std::size_t>(k)], in_->location());
}

}  // namespace tx::readers
