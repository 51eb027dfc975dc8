#include "core/table.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace tx {

Column& Table::add(std::string name, std::string unit) {
  columns_.push_back(Column{std::move(name), std::move(unit), {}});
  return columns_.back();
}

Column* Table::find(const std::string& name) {
  for (auto& c : columns_)
    if (c.name == name) return &c;
  return nullptr;
}
const Column* Table::find(const std::string& name) const {
  for (const auto& c : columns_)
    if (c.name == name) return &c;
  return nullptr;
}

void Table::write_csv(const std::filesystem::path& path) const {
  const std::size_t n = rows();
  for (const auto& c : columns_)
    if (c.values.size() != n)
      throw InternalError("Table::write_csv: column '" + c.name + "' has " + std::to_string(c.values.size()) +
                          " rows, expected " + std::to_string(n));
  if (std::filesystem::is_directory(path)) throw InputError(path.string(), "is a directory, expected a file name");
  std::filesystem::path tmp = path;
  tmp += ".partial";
  {
    std::ofstream out(tmp);
    if (!out)
      throw InputError(path.string(), "cannot open " + tmp.string() + " for writing (folder missing or not writable?)");
    for (std::size_t k = 0; k < columns_.size(); ++k)
      out << (k ? "," : "") << columns_[k].name << " [" << columns_[k].unit << "]";
    out << '\n';
    char buf[64];
    for (std::size_t r = 0; r < n; ++r) {
      for (std::size_t k = 0; k < columns_.size(); ++k) {
        if (k) out << ',';
        const double v = columns_[k].values[r];
        if (std::isnan(v)) continue;
        auto res = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
        out.write(buf, res.ptr - buf);
      }
      out << '\n';
    }
    if (!out) {
      std::filesystem::remove(tmp);
      throw InputError(path.string(), "write failed (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(tmp, ec);  // no temporary left behind
    throw InputError(path.string(), "cannot replace it: " + why);
  }
}

Table Table::read_csv(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw InputError(path.string(), "no such file");
  if (std::filesystem::is_directory(path)) throw InputError(path.string(), "is a directory, expected a CSV file");
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), std::string("cannot read: ") + std::strerror(errno));
  Table t;
  std::string line;
  if (!std::getline(in, line)) throw InputError(path.string() + ":1", "empty file, expected a header line");
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      const auto a = cell.rfind(" ["), b = cell.rfind(']');
      if (a == std::string::npos || b == std::string::npos || b < a)
        throw InputError(path.string() + ":1", "column '" + cell + "': expected 'name [unit]'");
      t.add(cell.substr(0, a), cell.substr(a + 2, b - a - 2));
    }
  }
  long lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    std::size_t col = 0, start = 0;
    for (;;) {
      const std::size_t end = line.find(',', start);
      const std::string_view cell(line.data() + start, (end == std::string::npos ? line.size() : end) - start);
      if (col >= t.columns_.size()) throw InputError(path.string(), lineno, "more fields than header columns");
      double v = std::nan("");
      if (!cell.empty()) {
        auto [p, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
        if (ec != std::errc() || p != cell.data() + cell.size())
          throw InputError(path.string(), lineno,
                           "column '" + t.columns_[col].name + "': expected a number, got '" + std::string(cell) + "'");
      }
      t.columns_[col].values.push_back(v);
      ++col;
      if (end == std::string::npos) break;
      start = end + 1;
    }
    if (col != t.columns_.size())
      throw InputError(path.string(), lineno,
                       "expected " + std::to_string(t.columns_.size()) + " fields, got " + std::to_string(col));
  }
  return t;
}

}  // namespace tx
