#pragma once
// Minimal reader for the YADE reference CSV.gz fixtures (test-only; the real YADE reader
// belongs to readers/). Every column is numeric.
#include <zlib.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace tx::test {

struct Csv {
  std::map<std::string, std::vector<double>> col;
  std::size_t rows = 0;
  const std::vector<double>& operator[](const std::string& name) const {
    auto it = col.find(name);
    if (it == col.end()) throw std::runtime_error("csv: no column " + name);
    return it->second;
  }
};

inline Csv read_csv_gz(const std::string& path) {
  gzFile gz = gzopen(path.c_str(), "rb");
  if (!gz) throw std::runtime_error("cannot open " + path);
  std::string text;
  char buf[1 << 16];
  int n;
  while ((n = gzread(gz, buf, sizeof buf)) > 0) text.append(buf, static_cast<std::size_t>(n));
  gzclose(gz);
  Csv csv;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::istringstream h(line);
    std::string name;
    while (std::getline(h, name, ',')) names.push_back(name);
  }
  std::vector<std::vector<double>*> cols;
  for (const auto& nm : names) cols.push_back(&csv.col[nm]);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const char* p = line.c_str();
    for (std::size_t k = 0; k < cols.size(); ++k) {
      char* end = nullptr;
      cols[k]->push_back(std::strtod(p, &end));
      p = *end == ',' ? end + 1 : end;
    }
    ++csv.rows;
  }
  return csv;
}

/// Reads a JSON number or a 3x3 nested array by key path "a" or "a.b" from a small JSON
/// file, by text search (the fixtures are YADE's pretty-printed JSON; enough for tests).
inline std::vector<double> json_numbers(const std::string& path, const std::string& key, std::size_t count) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open " + path);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string s = ss.str();
  std::size_t pos = 0;
  std::istringstream keys(key);
  std::string part;
  while (std::getline(keys, part, '.')) {
    pos = s.find("\"" + part + "\"", pos);
    if (pos == std::string::npos) throw std::runtime_error("json: no key " + key);
    pos += part.size() + 2;
  }
  pos = s.find(':', pos) + 1;
  std::vector<double> out;
  while (out.size() < count) {
    while (pos < s.size() && (s[pos] == ' ' || s[pos] == '\n' || s[pos] == '[' || s[pos] == ',' || s[pos] == ']'))
      ++pos;
    char* end = nullptr;
    out.push_back(std::strtod(s.c_str() + pos, &end));
    pos = static_cast<std::size_t>(end - s.c_str());
  }
  return out;
}

}  // namespace tx::test
