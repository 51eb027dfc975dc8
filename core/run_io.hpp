#pragma once
/// \file HDF5 run format, schema v1 (docs/run-format.md).
///
/// The writer appends frame by frame and flushes after each, so a writer killed at any moment
/// leaves a file whose complete frames all read back; it writes `<path>.partial` and renames it
/// to `<path>` in finish(), so an existing run is never half-overwritten.
#include <filesystem>
#include <memory>
#include <string>

#include "core/frame_sink.hpp"
#include "core/frame_source.hpp"
#include "core/run.hpp"
#include "core/table.hpp"

namespace tx {

struct RunWriterOptions {
  int deflate_level = 1;   ///< 0 = no compression; applies to datasets of >= 4096 rows
  bool overwrite = false;  ///< replace an existing final file in finish()
  /// The writer's caller can continue a `.partial` (simulate --resume). If false (convert), a
  /// `.partial` left by an interrupted writer is only a leftover: overwrite replaces it, and
  /// the message without overwrite does not offer --resume.
  bool resumable = true;
};

/// The HDF5 run writer, a FrameSink (core/frame_sink.hpp): `convert` writes through the sink
/// calls, the simulator through the constructor with the metadata and append/finish.
class RunWriter : public FrameSink {
 public:
  /// A writer of a new run at `path` whose file is created by begin(meta).
  /// Throws InputError if `path` exists and !opts.overwrite, or a `.partial` is in the way.
  explicit RunWriter(const std::filesystem::path& path, RunWriterOptions opts = {});
  /// Starts a new run at `path` (the constructor above, then begin(meta)); writes to
  /// `path + ".partial"` until finish().
  RunWriter(const std::filesystem::path& path, const RunMeta& meta, RunWriterOptions opts = {});
  /// Resumes `path + ".partial"` (left by an interrupted writer): drops an incomplete last
  /// frame and appends after the last complete one.
  static std::unique_ptr<RunWriter> resume(const std::filesystem::path& path, RunWriterOptions opts = {});
  ~RunWriter() override;  ///< without finish(): closes and leaves the .partial file (its frames readable)
  RunWriter(const RunWriter&) = delete;
  RunWriter& operator=(const RunWriter&) = delete;

  /// Creates `path + ".partial"` with the run's metadata (once).
  void begin(const RunMeta& meta) override;
  /// Appends one frame (validated first) and flushes the file.
  void append(const Frame& frame);
  void write(const Frame& frame) override { append(frame); }
  std::size_t frame_count() const;
  std::size_t frames_written() const override { return frame_count(); }
  /// Closes the file and renames `.partial` to the final path.
  void finish();
  void commit() override { finish(); }
  /// Closes and removes the `.partial` (a conversion that failed is redone, not resumed).
  void discard() noexcept override;
  const std::filesystem::path& partial_path() const;

 private:
  struct Impl;
  explicit RunWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Reads a run file (a finished run or a .partial one). Checks the schema version and every
/// dataset's shape and values; errors name the file and dataset.
class RunReader : public FrameSource {
 public:
  explicit RunReader(const std::filesystem::path& path);
  ~RunReader() override;
  const RunMeta& meta() const override;
  /// Number of complete frames.
  std::size_t frame_count() const;
  Frame frame(std::size_t k) const;
  /// Streaming interface: frames in order.
  std::optional<Frame> next() override;
  const std::filesystem::path& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes (replacing) the analysis table `/analysis/<name>` into an existing run file (only
/// when the user asks: `triaxkit analyze --store`; the table goes beside the run by default).
void write_analysis_table(const std::filesystem::path& run_path, const std::string& name, const Table& table);
/// Reads `/analysis/<name>` back.
Table read_analysis_table(const std::filesystem::path& run_path, const std::string& name);

}  // namespace tx
