#include "readers/dump_frame.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "core/error.hpp"

namespace tx::readers {

int DumpFrame::column(std::string_view name) const {
  for (std::size_t k = 0; k < columns.size(); ++k)
    if (columns[k] == name) return static_cast<int>(k);
  return -1;
}

bool DumpFrame::periodic(int k) const {
  std::vector<std::string_view> f;
  split_blanks(box_flags, f);
  // Triclinic flags start with "xy xz yz"; the last three words are the boundary flags.
  if (f.size() < 3) return false;
  std::string_view w = f[f.size() - 3 + static_cast<std::size_t>(k)];
  return w == "pp";
}

DumpReader::DumpReader(std::vector<std::filesystem::path> files) : files_(std::move(files)) {
  if (files_.empty()) throw InputError("", "dump reader: no input files given");
}

DumpReader::DumpReader(std::unique_ptr<LineReader> input) : in_(std::move(input)) {}

bool DumpReader::open_next_file() {
  if (in_) bytes_done_ += in_->bytes();
  in_.reset();
  if (next_file_ >= files_.size()) return false;
  in_ = std::make_unique<LineReader>(files_[next_file_++]);
  units_.clear();
  return true;
}

bool DumpReader::next_line(std::string_view& line) {
  if (has_pending_) {
    has_pending_ = false;
    line = pending_;
    return true;
  }
  return in_ && in_->next(line);
}

namespace {
bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }
}  // namespace

/// Finds the first line of the next frame, moving on to the next file at the end of one.
bool DumpReader::find_frame_start(std::string_view& line) {
  for (;;) {
    if (!in_ && !open_next_file()) return false;
    if (next_line(line)) {
      if (trim(line).empty()) continue;  // blank lines between frames or at the end
      return true;
    }
    if (files_.empty()) {  // single in-memory input
      bytes_done_ += in_->bytes();
      in_.reset();
      return false;
    }
    if (!open_next_file()) return false;
  }
}

std::string_view DumpReader::need_line(const char* what) {
  std::string_view l;
  if (!next_line(l))
    throw InputError(in_->location(), std::string("unexpected end of file: expected ") + what + " (file cut?)");
  return trim(l);
}

/// The ITEM: lines from `line` up to the column line; sets f.rows and returns the line of the row count.
long DumpReader::read_header(DumpFrame& f, std::string_view line) {
  bool have_step = false, have_count = false, have_box = false;
  std::int64_t count = 0;
  long count_line = 0;
  for (;;) {
    std::string_view t = trim(line);
    if (!starts_with(t, "ITEM:")) {
      throw InputError(in_->location(),
                       have_step ? "expected an 'ITEM:' header line, got '" + std::string(t.substr(0, 40)) + "'"
                                 : "expected 'ITEM: TIMESTEP' (start of a frame), got '" +
                                       std::string(t.substr(0, 40)) + "' (more rows than the frame header declared?)");
    }
    std::string_view item = trim(t.substr(5));
    if (item == "TIMESTEP") {
      if (have_step) throw InputError(in_->location(), "second 'ITEM: TIMESTEP' in one frame header");
      f.step = parse_int(need_line("the timestep"), "TIMESTEP", in_->location());
      have_step = true;
    } else if (item == "TIME") {
      f.time = parse_double(need_line("the time"), "TIME", in_->location());
    } else if (item == "UNITS") {
      units_ = std::string(need_line("the units style"));
    } else if (starts_with(item, "NUMBER OF ")) {
      std::string_view what = item.substr(10);
      if (what != "ATOMS" && what != "ENTRIES")
        throw InputError(in_->location(), "unknown item 'NUMBER OF " + std::string(what) + "'");
      count = parse_int(need_line("the row count"), what, in_->location());
      count_line = in_->line_number();
      if (count < 0) throw InputError(in_->location(), "column 'NUMBER OF " + std::string(what) + "': negative count");
      have_count = true;
    } else if (starts_with(item, "BOX BOUNDS")) {
      read_box_bounds(f, item);
      have_box = true;
    } else if (starts_with(item, "ATOMS") || starts_with(item, "ENTRIES")) {
      f.local = starts_with(item, "ENTRIES");
      split_blanks(item.substr(f.local ? 7 : 5), fields_);
      for (std::string_view c : fields_) f.columns.emplace_back(c);
      if (!have_step) throw InputError(in_->location(), "frame header has no 'ITEM: TIMESTEP'");
      if (!have_count) throw InputError(in_->location(), "frame header has no 'ITEM: NUMBER OF ATOMS/ENTRIES'");
      if (!have_box) throw InputError(in_->location(), "frame header has no 'ITEM: BOX BOUNDS'");
      if (f.columns.empty()) throw InputError(in_->location(), "the column line names no columns");
      f.rows = static_cast<std::size_t>(count);
      return count_line;
    } else {
      throw InputError(in_->location(), "unknown item 'ITEM: " + std::string(item.substr(0, 40)) + "'");
    }
    std::string_view l;
    if (!next_line(l))
      throw InputError(in_->location(), "unexpected end of file inside the frame header of step " +
                                            std::to_string(f.step) + " (file cut?)");
    line = l;
  }
}

void DumpReader::read_box_bounds(DumpFrame& f, std::string_view item) {
  f.box_flags = std::string(trim(item.substr(10)));
  bool triclinic = starts_with(f.box_flags, "xy");
  std::array<double, 3> tilt{};
  for (int k = 0; k < 3; ++k) {
    std::string_view l = need_line("a box bounds line");
    split_blanks(l, fields_);
    std::size_t want = triclinic ? 3 : 2;
    if (fields_.size() != want)
      throw InputError(in_->location(), "BOX BOUNDS: expected " + std::to_string(want) + " numbers, got " +
                                            std::to_string(fields_.size()));
    static const char* kLo[] = {"xlo", "ylo", "zlo"};
    static const char* kHi[] = {"xhi", "yhi", "zhi"};
    f.box[2 * k] = parse_double(fields_[0], kLo[k], in_->location());
    f.box[2 * k + 1] = parse_double(fields_[1], kHi[k], in_->location());
    if (triclinic) tilt[k] = parse_double(fields_[2], "tilt", in_->location());
  }
  if (triclinic) f.tilt = tilt;
}

namespace {
/// Fast path of a row: tokenises and parses in one pass, appending `nc` values; false (values
/// then partly appended) for anything unusual: a wrong count, a leading '+', a bad or non-finite number.
bool parse_row_fast(std::string_view l, std::size_t nc, std::vector<double>& values) {
  const char* q = l.data();
  const char* e = q + l.size();
  std::size_t c = 0;
  for (;;) {
    while (q < e && (*q == ' ' || *q == '\t')) ++q;
    if (q == e) break;
    if (c == nc || *q == '+') return false;
    double v;
    std::from_chars_result fr = std::from_chars(q, e, v);
    if (fr.ec != std::errc() || (fr.ptr < e && *fr.ptr != ' ' && *fr.ptr != '\t') || !std::isfinite(v)) return false;
    values.push_back(v);
    ++c;
    q = fr.ptr;
  }
  return c == nc;
}
}  // namespace

void DumpReader::read_rows(DumpFrame& f) {
  const std::size_t nc = f.columns.size();
  // Reserve from the declared count only up to a bound: a header that lies must not allocate.
  f.values.reserve(std::min<std::size_t>(f.rows, 4096) * nc);
  f.first_row_line = in_->line_number() + 1;
  const char* kind = f.local ? "entries" : "atoms";
  for (std::size_t r = 0; r < f.rows; ++r) {
    std::string_view l;
    if (!next_line(l))
      throw InputError(in_->location(), "unexpected end of file: the frame of step " + std::to_string(f.step) +
                                            " declares " + std::to_string(f.rows) + " " + kind + ", got " +
                                            std::to_string(r) + " (file cut?)");
    // Anything the fast path does not take re-runs the row through the checking path below, which throws.
    if (parse_row_fast(l, nc, f.values)) continue;
    f.values.resize(r * nc);
    split_blanks(l, fields_);
    if (fields_.size() != nc) {
      if (!fields_.empty() && starts_with(fields_[0], "ITEM:"))
        throw InputError(in_->location(), "the frame of step " + std::to_string(f.step) + " declares " +
                                              std::to_string(f.rows) + " " + kind + ", but only " + std::to_string(r) +
                                              " rows follow");
      throw InputError(in_->location(), "expected " + std::to_string(nc) + " columns, got " +
                                            std::to_string(fields_.size()) +
                                            (fields_.size() < nc ? " (line cut?)" : ""));
    }
    for (std::size_t c = 0; c < nc; ++c) {
      double v;
      if (!try_parse_double(fields_[c], v)) v = parse_double(fields_[c], f.columns[c], in_->location());
      f.values.push_back(v);
    }
  }
}

/// A header that declares fewer rows than follow is the cause of what goes wrong next (a
/// contact dump naming atoms this frame lacks): name it here. The next line is kept for the
/// next frame.
void DumpReader::check_no_extra_rows(const DumpFrame& f, long count_line) {
  const char* kind = f.local ? "entries" : "atoms";
  std::string_view l;
  while (in_ && in_->next(l)) {
    if (trim(l).empty()) continue;
    if (!starts_with(trim(l), "ITEM:"))
      throw InputError(in_->location(), "expected 'ITEM: TIMESTEP' after the " + std::to_string(f.rows) + " " + kind +
                                            " that the frame of step " + std::to_string(f.step) + " declares (line " +
                                            std::to_string(count_line) +
                                            "), got a data row: more rows than its NUMBER OF " +
                                            (f.local ? "ENTRIES" : "ATOMS") + " says?");
    pending_.assign(l.data(), l.size());
    has_pending_ = true;
    break;
  }
}

bool DumpReader::next(DumpFrame& f) {
  std::string_view line;
  if (!find_frame_start(line)) return false;
  f.file = in_->name();
  f.time.reset();
  f.tilt.reset();
  f.columns.clear();
  f.values.clear();
  f.rows = 0;
  f.header_line = in_->line_number();
  const long count_line = read_header(f, line);
  f.units = units_;
  read_rows(f);
  check_no_extra_rows(f, count_line);
  return true;
}

}  // namespace tx::readers
