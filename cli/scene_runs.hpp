#pragma once
/// \file Running a scene many times with different --set overrides (`study`, `calibrate`):
/// each run is <dir>/run_<index>.h5, its wall time <dir>/run_<index>.time once it is complete
/// (what --resume keeps), and a child process's stderr <dir>/run_<index>.err.
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace tx::cli {

/// One simulation of the scene.
struct SceneRun {
  std::size_t index = 0;          ///< file names run_<index>.*
  std::vector<std::string> sets;  ///< key=value overrides on top of the common --set list
  double wall_seconds = NAN;
  std::string status = "ok";  ///< "ok", "unstable: ...", "refused: ..."
  bool reused = false;        ///< kept from an earlier study (--resume)
  /// continued from the .partial an interrupted earlier study left (--resume); its time is
  /// that of the continuation only
  bool continued = false;
  std::string note;  ///< e.g. why a continuation was given up and the run started again
};

std::filesystem::path run_path(const std::filesystem::path& dir, std::size_t index);

/// The resolved scene of a run (every key = value), as --resume compares it.
std::map<std::string, std::string> canonical_scene(const std::filesystem::path& scene,
                                                   const std::vector<std::string>& base_sets, const SceneRun& run);

/// The resolved scene a triaxkit run stored (provenance scene_canonical, one "key = value" a
/// line); empty for runs of other codes or written before it was stored.
std::map<std::string, std::string> stored_scene(const std::map<std::string, std::string>& provenance);

/// Runs `runs`: with jobs <= 1 in this process one after the other, with all cores; with
/// jobs > 1 as single-threaded child processes (`triaxkit simulate`), `jobs` at a time (HDF5
/// is not thread-safe, so concurrent runs need processes). With `resume`, a complete earlier
/// run of exactly the same scene in `dir` is kept with its recorded time (reused = true), not
/// run again, and an interrupted one (<run>.partial of the same scene) continues from its last
/// complete frame (continued = true; if the continuation fails, the run starts again from the
/// beginning, with `note` saying why). `finished` is called for each run as it completes (the kept ones first); the
/// time file of a new run is written after it returns, if the status is still ok.
/// Threads: unless the user chose numerics.threads (in base_sets or a run's sets), every run
/// gets the same number, so that the times compare.
void run_scenes(const std::filesystem::path& scene, const std::vector<std::string>& base_sets,
                std::vector<SceneRun*> runs, const std::filesystem::path& dir, int jobs, bool resume,
                const std::function<void(SceneRun&)>& finished);

}  // namespace tx::cli
