#pragma once
/// \file The LAMMPS/LIGGGHTS text dump layout (`dump custom` and `dump local`): frame by frame
/// over one or many files, every value checked. A frame is
/// ```
/// ITEM: TIMESTEP / <step> / ITEM: NUMBER OF ATOMS|ENTRIES / <n> / ITEM: BOX BOUNDS <flags> /
/// 3 lines "lo hi [tilt]" / ITEM: ATOMS|ENTRIES <column names> / n rows
/// ```
/// optionally preceded by `ITEM: UNITS` / `ITEM: TIME` sections (dump_modify units/time yes).
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/line_reader.hpp"

namespace tx::readers {

/// One frame of a dump, values as in the file (source units).
struct DumpFrame {
  std::int64_t step = 0;
  std::optional<double> time;                 ///< ITEM: TIME (source time units)
  std::string units;                          ///< ITEM: UNITS, if the file has it
  bool local = false;                         ///< `dump local` (ENTRIES) rather than atoms
  std::string box_flags;                      ///< e.g. "pp pp pp", "ff ff ff", "xy xz yz pp pp pp"
  std::array<double, 6> box{};                ///< xlo xhi ylo yhi zlo zhi (source units)
  std::optional<std::array<double, 3>> tilt;  ///< xy xz yz of a triclinic box
  std::vector<std::string> columns;           ///< column names of the ATOMS/ENTRIES line
  std::size_t rows = 0;
  std::vector<double> values;  ///< rows x columns, row-major
  std::string file;            ///< file the frame came from
  long header_line = 0;        ///< line of "ITEM: TIMESTEP"
  long first_row_line = 0;     ///< line of the first data row

  double at(std::size_t row, std::size_t col) const { return values[row * columns.size() + col]; }
  /// Index of a column, -1 if absent.
  int column(std::string_view name) const;
  std::string row_location(std::size_t row) const {
    return file + ":" + std::to_string(first_row_line + static_cast<long>(row));
  }
  std::string header_location() const { return file + ":" + std::to_string(header_line); }
  /// Box periodic along axis k (flags "pp"), from the box line.
  bool periodic(int k) const;
};

/// Reads frames of a dump series (the files in the given order; each may be gzip).
class DumpReader {
 public:
  explicit DumpReader(std::vector<std::filesystem::path> files);
  /// A single in-memory input (fuzzing, tests).
  explicit DumpReader(std::unique_ptr<LineReader> input);
  /// Reads the next frame into `f` (buffers reused); false after the last frame.
  /// Throws InputError "file:line: ..." for anything malformed.
  bool next(DumpFrame& f);
  /// Decompressed bytes read so far.
  std::uint64_t bytes() const { return bytes_done_ + (in_ ? in_->bytes() : 0); }
  const std::vector<std::filesystem::path>& files() const { return files_; }

 private:
  bool open_next_file();
  bool next_line(std::string_view& line);
  std::vector<std::filesystem::path> files_;
  std::size_t next_file_ = 0;
  std::unique_ptr<LineReader> in_;
  std::uint64_t bytes_done_ = 0;
  std::string units_;    // sticky ITEM: UNITS
  std::string pending_;  // first line of the next frame, read ahead at the end of a frame
  bool has_pending_ = false;
  std::vector<std::string_view> fields_;
};

}  // namespace tx::readers
