#pragma once
/// \file A stream of frames: what the analysis consumes, whatever produced the run
/// (a triaxkit HDF5 run, a LIGGGHTS/LAMMPS dump series, a YADE export). Frames come one at a
/// time so a multi-gigabyte series never needs the memory of all its frames.
#include <optional>

#include "core/run.hpp"

namespace tx {

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Run metadata (available before the first frame).
  virtual const RunMeta& meta() const = 0;
  /// The next frame, or std::nullopt after the last. Throws InputError on bad input.
  virtual std::optional<Frame> next() = 0;
};

}  // namespace tx
