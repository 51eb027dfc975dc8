#pragma once
/// \file Buffered line-by-line reading of plain or gzip-compressed text (gzip detected by its
/// magic bytes, not the file name), with 1-based line numbers for `file:line:` errors, the
/// field splitting and the number parsing every text reader shares (std::from_chars;
/// non-finite values rejected). In core so that both the readers of DEM output (readers/) and
/// the lab data readers (lab/) use this one tokenizer.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace tx {

/// A source of bytes (a file, a gzip stream, a memory buffer).
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  /// Reads up to n bytes into buf; returns 0 at the end. Throws InputError on I/O errors.
  virtual std::size_t read(char* buf, std::size_t n) = 0;
};

/// Opens a file for reading; gzip (magic 1f 8b) is decompressed on the fly.
/// Throws InputError("<file>", "cannot open ...") if the file cannot be read.
std::unique_ptr<ByteSource> open_bytes(const std::filesystem::path& path);
/// A source over a memory buffer (not copied: the buffer must outlive the source).
std::unique_ptr<ByteSource> memory_bytes(std::string_view data);
/// True if the file starts with the gzip magic bytes.
bool is_gzip(const std::filesystem::path& path);
/// The first up to n bytes of a file (decompressed if gzip); for sniffing formats.
std::string head_bytes(const std::filesystem::path& path, std::size_t n = 4096);

/// Reads lines from a ByteSource in large blocks. Lines are returned as views into the internal
/// buffer, valid until the next call of next(). A trailing '\r' is stripped.
class LineReader {
 public:
  /// \param name the file name used in error locations
  LineReader(std::unique_ptr<ByteSource> src, std::string name);
  explicit LineReader(const std::filesystem::path& path);
  /// The next line, or false at the end of input.
  bool next(std::string_view& line);
  /// 1-based number of the line last returned by next() (0 before the first).
  long line_number() const { return line_; }
  const std::string& name() const { return name_; }
  /// "file:line" of the line last returned.
  std::string location() const { return name_ + ":" + std::to_string(line_); }
  /// Bytes consumed so far (decompressed).
  std::uint64_t bytes() const { return bytes_; }

 private:
  bool fill();
  std::unique_ptr<ByteSource> src_;
  std::string name_;
  std::vector<char> buf_;
  std::size_t begin_ = 0, end_ = 0;
  bool eof_ = false;
  long line_ = 0;
  std::uint64_t bytes_ = 0;
};

/// Splits on blanks (space, tab) into `out` (cleared first); no allocation once `out` is warm.
void split_blanks(std::string_view line, std::vector<std::string_view>& out);
/// Splits on `sep` (CSV without quoting) into `out`; fields are trimmed of blanks.
void split_char(std::string_view line, char sep, std::vector<std::string_view>& out);
/// Splits on `sep` where a field may be double-quoted (a quoted field keeps its separators; ""
/// inside quotes is a literal quote), into `out` (cleared first); fields are trimmed of blanks.
/// For the CSV of lab software (GDSLAB quotes every field; localised decimals "1,5").
void split_quoted(std::string_view line, char sep, std::vector<std::string>& out);
/// `s` without leading and trailing blanks (space, tab).
std::string_view trim(std::string_view s);

/// Parses a finite double. Throws InputError(location, "column '<column>': expected a number,
/// got '<text>'") or "... not a finite number" for nan/inf.
double parse_double(std::string_view text, std::string_view column, const std::string& location);
/// Parses an integer (also accepts an integral float such as "3" or "3.0").
std::int64_t parse_int(std::string_view text, std::string_view column, const std::string& location);
/// Non-throwing variant: true and the value if `text` is a finite number.
bool try_parse_double(std::string_view text, double& value);

/// Shortest round-trip text of a double ("2e-07", "0.027"), for provenance and messages.
std::string format_number(double v);
/// v rounded to `digits` significant digits in printf's %g form ("8.15", "1.4e+06"): numbers
/// in messages and notes where the round-trip text would be noise.
std::string format_significant(double v, int digits = 6);

/// Sorts paths in natural order (numbers inside names compared by value: dump.200 < dump.1000).
void natural_sort(std::vector<std::filesystem::path>& paths);

}  // namespace tx
