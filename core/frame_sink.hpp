#pragma once
/// \file Where frames go: the writer side of FrameSource. A sink is told the run's metadata once
/// (begin), takes frames one at a time (write) and makes its output final (commit); a sink that
/// is destroyed or discarded before commit leaves no output that could pass for a finished one.
///
/// Implemented by the HDF5 run writer (core/run_io.hpp, RunWriter); `triaxkit convert` writes
/// through it (copy_frames). Another format's writer plugs in the same way: a LAMMPS data/dump
/// exporter would open its folder in begin() (meta.scene_text and the first frame give what a
/// data file needs: it may hold the first frame until write() brings it), append one dump
/// snapshot per write(), and in commit() write its input script and rename the folder from its
/// temporary name, so that convert can send any source to it without knowing the format.
#include <cstddef>

#include "core/frame_source.hpp"
#include "core/run.hpp"

namespace tx {

class FrameSink {
 public:
  virtual ~FrameSink() = default;
  /// Starts the output with the run's metadata; called once, before the first write().
  virtual void begin(const RunMeta& meta) = 0;
  /// Appends one frame. Throws InputError for a frame the format cannot hold.
  virtual void write(const Frame& frame) = 0;
  /// Frames written so far.
  virtual std::size_t frames_written() const = 0;
  /// Makes the output final (e.g. renames a temporary file); no write() after it.
  virtual void commit() = 0;
  /// Drops what was written (no temporary left behind); safe to call at any time, never throws.
  virtual void discard() noexcept = 0;
};

/// Streams every frame of `source` into `sink` (begin with the source's metadata, write each
/// frame, commit; one frame in memory at a time). An exception before the commit discards the
/// sink and is rethrown, so a failed copy leaves nothing behind; one from commit() itself is
/// passed on as is (its message says where the output was left). Returns the frames written.
std::size_t copy_frames(FrameSource& source, FrameSink& sink);

}  // namespace tx
