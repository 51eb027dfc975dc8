#include "core/line_reader.hpp"

#include <algorithm>
#include <boost/iostreams/device/file.hpp>
#include <boost/iostreams/filter/gzip.hpp>
#include <boost/iostreams/filtering_streambuf.hpp>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "core/error.hpp"

namespace tx {
namespace {

class FileBytes : public ByteSource {
 public:
  explicit FileBytes(const std::filesystem::path& p) : name_(p.string()) {
    f_ = std::fopen(name_.c_str(), "rb");
    if (!f_) throw InputError(name_, "cannot open file for reading");
  }
  ~FileBytes() override { std::fclose(f_); }
  std::size_t read(char* buf, std::size_t n) override {
    std::size_t got = std::fread(buf, 1, n, f_);
    if (got < n && std::ferror(f_)) throw InputError(name_, "read error");
    return got;
  }

 private:
  std::string name_;
  std::FILE* f_ = nullptr;
};

class GzipBytes : public ByteSource {
 public:
  explicit GzipBytes(const std::filesystem::path& p) : name_(p.string()) {
    namespace io = boost::iostreams;
    in_.push(io::gzip_decompressor(io::zlib::default_window_bits, 1 << 20));
    in_.push(io::file_source(name_, std::ios::binary));
  }
  std::size_t read(char* buf, std::size_t n) override {
    try {
      std::streamsize got = in_.sgetn(buf, static_cast<std::streamsize>(n));
      return got > 0 ? static_cast<std::size_t>(got) : 0;
    } catch (const boost::iostreams::gzip_error& e) {
      throw InputError(name_, std::string("gzip: corrupt or truncated compressed data (") + e.what() + ")");
    } catch (const std::ios_base::failure& e) {
      throw InputError(name_, std::string("gzip: read error (") + e.what() + ")");
    }
  }

 private:
  std::string name_;
  boost::iostreams::filtering_streambuf<boost::iostreams::input> in_;
};

class MemoryBytes : public ByteSource {
 public:
  explicit MemoryBytes(std::string_view d) : d_(d) {}
  std::size_t read(char* buf, std::size_t n) override {
    std::size_t k = std::min(n, d_.size() - pos_);
    std::memcpy(buf, d_.data() + pos_, k);
    pos_ += k;
    return k;
  }

 private:
  std::string_view d_;
  std::size_t pos_ = 0;
};

constexpr std::size_t kBlock = 1 << 16;  // 64 KiB reads (like cat); grown for longer lines

}  // namespace

bool is_gzip(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path.string(), "cannot open file for reading");
  unsigned char m[2] = {0, 0};
  f.read(reinterpret_cast<char*>(m), 2);
  return f.gcount() == 2 && m[0] == 0x1f && m[1] == 0x8b;
}

std::unique_ptr<ByteSource> open_bytes(const std::filesystem::path& path) {
  if (is_gzip(path)) return std::make_unique<GzipBytes>(path);
  return std::make_unique<FileBytes>(path);
}

std::unique_ptr<ByteSource> memory_bytes(std::string_view data) { return std::make_unique<MemoryBytes>(data); }

std::string head_bytes(const std::filesystem::path& path, std::size_t n) {
  std::unique_ptr<ByteSource> src = open_bytes(path);
  std::string out(n, '\0');
  std::size_t got = 0;
  while (got < n) {
    std::size_t k = src->read(out.data() + got, n - got);
    if (k == 0) break;
    got += k;
  }
  out.resize(got);
  return out;
}

LineReader::LineReader(std::unique_ptr<ByteSource> src, std::string name)
    : src_(std::move(src)), name_(std::move(name)), buf_(kBlock) {}

LineReader::LineReader(const std::filesystem::path& path) : LineReader(open_bytes(path), path.string()) {}

bool LineReader::fill() {
  // Move the unread tail to the front, grow if a single line fills the whole buffer.
  if (begin_ > 0) {
    std::memmove(buf_.data(), buf_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  if (end_ == buf_.size()) buf_.resize(buf_.size() * 2);
  std::size_t got = src_->read(buf_.data() + end_, buf_.size() - end_);
  if (got == 0) eof_ = true;
  end_ += got;
  return got > 0;
}

bool LineReader::next(std::string_view& line) {
  std::size_t scan_from = begin_;
  for (;;) {
    const char* start = buf_.data() + scan_from;
    const void* nl = std::memchr(start, '\n', end_ - scan_from);
    if (nl) {
      std::size_t stop = static_cast<std::size_t>(static_cast<const char*>(nl) - buf_.data());
      std::size_t len = stop - begin_;
      line = std::string_view(buf_.data() + begin_, len);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      bytes_ += len + 1;
      begin_ = stop + 1;
      ++line_;
      return true;
    }
    if (eof_) {
      if (begin_ == end_) return false;
      line = std::string_view(buf_.data() + begin_, end_ - begin_);  // last line without '\n'
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      bytes_ += end_ - begin_;
      begin_ = end_;
      ++line_;
      return true;
    }
    std::size_t scanned = end_ - begin_;
    fill();
    scan_from = begin_ + scanned;
  }
}

void split_blanks(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  const char* p = line.data();
  const char* e = p + line.size();
  while (p < e) {
    while (p < e && (*p == ' ' || *p == '\t')) ++p;
    if (p == e) break;
    const char* s = p;
    while (p < e && *p != ' ' && *p != '\t') ++p;
    out.emplace_back(s, static_cast<std::size_t>(p - s));
  }
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

void split_char(std::string_view line, char sep, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t start = 0;
  for (;;) {
    std::size_t k = line.find(sep, start);
    if (k == std::string_view::npos) {
      out.push_back(trim(line.substr(start)));
      return;
    }
    out.push_back(trim(line.substr(start, k - start)));
    start = k + 1;
  }
}

void split_quoted(std::string_view line, char sep, std::vector<std::string>& out) {
  out.clear();
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == sep) {
      out.emplace_back(trim(field));
      field.clear();
    } else {
      field += c;
    }
  }
  out.emplace_back(trim(field));
}

bool try_parse_double(std::string_view t, double& v) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  const char* e = t.data() + t.size();
  std::from_chars_result r = std::from_chars(t.data(), e, v);
  if (r.ec == std::errc::result_out_of_range && r.ptr == e && t.size() < 64) {
    // Subnormal values (e.g. 4.9e-320) are legal output; strtod returns them (or +-inf on overflow).
    std::string z(t);
    v = std::strtod(z.c_str(), nullptr);
    return std::isfinite(v);
  }
  return r.ec == std::errc() && r.ptr == e && std::isfinite(v);
}

namespace {
std::string shown(std::string_view t) {
  std::string s(t.substr(0, 40));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  if (t.size() > 40) s += "...";
  return s;
}
}  // namespace

double parse_double(std::string_view text, std::string_view column, const std::string& location) {
  double v = 0;
  if (try_parse_double(text, v)) return v;
  std::string_view t = text;
  if (!t.empty() && (t.front() == '+' || t.front() == '-')) t.remove_prefix(1);
  double probe = 0;
  const char* e = t.data() + t.size();
  std::from_chars_result r = std::from_chars(t.data(), e, probe);
  if (!t.empty() && r.ec == std::errc() && r.ptr == e)  // parsed, so it was nan or inf
    throw InputError(location, "column '" + std::string(column) + "': not a finite number '" + shown(text) + "'");
  if (r.ec == std::errc::result_out_of_range)
    throw InputError(location, "column '" + std::string(column) + "': number out of range '" + shown(text) + "'");
  throw InputError(location, "column '" + std::string(column) + "': expected a number, got '" + shown(text) + "'");
}

std::int64_t parse_int(std::string_view text, std::string_view column, const std::string& location) {
  std::string_view t = text;
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  std::int64_t v = 0;
  const char* e = t.data() + t.size();
  std::from_chars_result r = std::from_chars(t.data(), e, v);
  if (!t.empty() && r.ec == std::errc() && r.ptr == e) return v;
  double d = parse_double(text, column, location);
  if (d != std::floor(d) || std::fabs(d) > 9.0e15)
    throw InputError(location, "column '" + std::string(column) + "': expected an integer, got '" + shown(text) + "'");
  return static_cast<std::int64_t>(d);
}

std::string format_number(double v) {
  char buf[64];
  std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string format_significant(double v, int digits) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

void natural_sort(std::vector<std::filesystem::path>& paths) {
  auto less = [](const std::string& a, const std::string& b) {
    std::size_t i = 0, j = 0;
    while (i < a.size() && j < b.size()) {
      bool da = a[i] >= '0' && a[i] <= '9', db = b[j] >= '0' && b[j] <= '9';
      if (da && db) {
        std::size_t i2 = i, j2 = j;
        while (i2 < a.size() && a[i2] >= '0' && a[i2] <= '9') ++i2;
        while (j2 < b.size() && b[j2] >= '0' && b[j2] <= '9') ++j2;
        std::string_view na(a.data() + i, i2 - i), nb(b.data() + j, j2 - j);
        while (na.size() > 1 && na.front() == '0') na.remove_prefix(1);
        while (nb.size() > 1 && nb.front() == '0') nb.remove_prefix(1);
        if (na.size() != nb.size()) return na.size() < nb.size();
        if (na != nb) return na < nb;
        i = i2;
        j = j2;
      } else {
        if (a[i] != b[j]) return a[i] < b[j];
        ++i;
        ++j;
      }
    }
    return a.size() - i < b.size() - j;
  };
  std::stable_sort(paths.begin(), paths.end(), [&](const std::filesystem::path& x, const std::filesystem::path& y) {
    return less(x.string(), y.string());
  });
}

}  // namespace tx
