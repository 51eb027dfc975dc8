#pragma once
/// \file The generic CSV layout (docs/generic-csv.md) for PFC and other codes whose users can
/// export tables: `grains.csv` (one row per grain per frame) and optionally `contacts.csv`
/// (one row per force of groups 1-3), both sorted by `step`, plain or gzip. Header names may
/// carry units ("x [mm]", "fx [kN]"); lengths without a unit are in ReaderOptions::length_unit.
#include <filesystem>
#include <memory>
#include <vector>

#include "core/frame_source.hpp"
#include "core/line_reader.hpp"
#include "readers/reader_options.hpp"

namespace tx::readers {

class GenericCsvSource : public FrameSource {
 public:
  /// \param paths a directory holding grains.csv[.gz] (+ contacts.csv[.gz]), or the grains file
  ///              (contacts file: same name with "grains" replaced by "contacts"), or both files
  GenericCsvSource(const std::vector<std::filesystem::path>& paths, const ReaderOptions& opts);
  /// In-memory tables (fuzzing, tests); `contacts` may be null.
  GenericCsvSource(std::unique_ptr<LineReader> grains, std::unique_ptr<LineReader> contacts, const ReaderOptions& opts);
  ~GenericCsvSource() override;
  const RunMeta& meta() const override;
  std::optional<Frame> next() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tx::readers
