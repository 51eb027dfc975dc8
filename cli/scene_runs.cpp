#include "cli/scene_runs.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/error.hpp"
#include "core/run_io.hpp"
#include "sim/driver.hpp"
#include "sim/scene.hpp"

namespace tx::cli {
namespace {

std::filesystem::path time_path(const std::filesystem::path& dir, std::size_t index) {
  return dir / ("run_" + std::to_string(index) + ".time");
}

/// Records a finished run's wall time beside it (for --resume), replacing the file whole.
void write_time(const std::filesystem::path& dir, std::size_t index, double seconds) {
  const std::filesystem::path p = time_path(dir, index), tmp = p.string() + ".tmp";
  {
    std::ofstream o(tmp);
    o.precision(17);
    o << seconds << "\n";
  }
  std::filesystem::rename(tmp, p);
}

/// Whether the run file `run` (complete or .partial) is of exactly this scene: every resolved
/// value but the threads, which the pool chooses.
bool same_scene(const std::filesystem::path& run, const std::map<std::string, std::string>& want) {
  if (!std::filesystem::exists(run)) return false;
  try {
    RunReader reader(run);
    auto got = stored_scene(reader.meta().provenance);
    if (got.empty()) return false;  // no stored scene: cannot be shown to be the same
    auto a = want;
    a.erase("numerics.threads");
    got.erase("numerics.threads");
    return a == got;
  } catch (const std::exception&) {  // unreadable or foreign file: run it again
    return false;
  }
}

/// --resume: the wall time of an earlier, complete run of exactly this scene, or NaN if it
/// must run (or continue).
double reusable_time(const std::filesystem::path& dir, std::size_t index,
                     const std::map<std::string, std::string>& want) {
  std::ifstream t(time_path(dir, index));
  double seconds = NAN;
  if (!(t >> seconds)) return NAN;
  return same_scene(run_path(dir, index), want) ? seconds : NAN;
}

/// Whether the user chose the threads (a run's own or a common --set); else the pool does.
bool threads_given(const SceneRun& r, const std::vector<std::string>& base_sets) {
  auto is_threads = [](const std::string& x) { return x.rfind("numerics.threads", 0) == 0; };
  return std::any_of(r.sets.begin(), r.sets.end(), is_threads) ||
         std::any_of(base_sets.begin(), base_sets.end(), is_threads);
}

std::vector<std::string> all_sets(const std::vector<std::string>& base_sets, const SceneRun& r) {
  std::vector<std::string> s = base_sets;
  s.insert(s.end(), r.sets.begin(), r.sets.end());
  return s;
}

/// Prepares the files of a run about to start; returns whether it continues its .partial
/// (r.continued: an interrupted run of the same scene, with --resume).
bool prepare(const std::filesystem::path& dir, SceneRun& r) {
  const std::filesystem::path out = run_path(dir, r.index), partial = out.string() + ".partial";
  std::filesystem::remove(out);
  std::filesystem::remove(time_path(dir, r.index));
  if (!r.continued) std::filesystem::remove(partial);
  return r.continued;
}

/// Simulates run `r` in this process (all the threads the driver chooses).
void simulate_here(const std::filesystem::path& scene_path, const std::vector<std::string>& base_sets, SceneRun& r,
                   const std::filesystem::path& dir) {
  sim::Scene sc = sim::load_scene(scene_path, all_sets(base_sets, r));
  sim::SimulationOptions so;
  so.resume = prepare(dir, r);
  so.output = run_path(dir, r.index);
  so.quiet = true;
  // every run with the same threads: a driver choosing them by the machine's load would
  // time some runs serial and some parallel
#ifdef _OPENMP
  if (!threads_given(r, base_sets)) sc.threads = omp_get_num_procs();
#endif
  const auto t0 = std::chrono::steady_clock::now();
  try {
    (void)sim::run_simulation(sc, so);
  } catch (const sim::SimulationError& e) {
    r.status = std::string("unstable: ") + e.what();
  } catch (const InputError& e) {
    r.status = std::string("refused: ") + e.what();
  }
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// `triaxkit simulate` of run `r` as a child process, one thread. Returns the pid.
pid_t spawn_simulation(const std::filesystem::path& scene_path, const std::vector<std::string>& base_sets, SceneRun& r,
                       const std::filesystem::path& dir) {
  std::vector<std::string> args = {"triaxkit", "simulate", scene_path.string(), "-o", run_path(dir, r.index).string(),
                                   "-q",       "--no-xdmf"};
  if (prepare(dir, r)) args.push_back("--resume");
  for (const auto& x : all_sets(base_sets, r)) args.insert(args.end(), {"--set", x});
  if (!threads_given(r, base_sets)) args.insert(args.end(), {"--set", "numerics.threads=1"});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const std::string err = (dir / ("run_" + std::to_string(r.index) + ".err")).string();
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, "/proc/self/exe", &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw InputError("study", std::string("cannot start a simulation process: ") + std::strerror(rc));
  return pid;
}

/// Status of a finished child run from its exit code and the last line of its stderr.
void collect_simulation(SceneRun& r, const std::filesystem::path& dir, int wait_status) {
  if (WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 0) return;
  std::ifstream in(dir / ("run_" + std::to_string(r.index) + ".err"));
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty() && line.rfind("warning:", 0) != 0) last = line;
  if (!WIFEXITED(wait_status)) last = "simulation process killed by signal " + std::to_string(WTERMSIG(wait_status));
  r.status = (last.find("simulation stopped") != std::string::npos ? "unstable: " : "refused: ") + last;
}

}  // namespace

std::map<std::string, std::string> stored_scene(const std::map<std::string, std::string>& provenance) {
  std::map<std::string, std::string> got;
  const auto it = provenance.find("scene_canonical");
  if (it == provenance.end()) return got;
  std::istringstream in(it->second);
  for (std::string line; std::getline(in, line);)
    if (const auto eq = line.find(" = "); eq != std::string::npos) got[line.substr(0, eq)] = line.substr(eq + 3);
  return got;
}

std::filesystem::path run_path(const std::filesystem::path& dir, std::size_t index) {
  return dir / ("run_" + std::to_string(index) + ".h5");
}

std::map<std::string, std::string> canonical_scene(const std::filesystem::path& scene,
                                                   const std::vector<std::string>& base_sets, const SceneRun& run) {
  return sim::load_scene(scene, all_sets(base_sets, run)).canonical;
}

void run_scenes(const std::filesystem::path& scene, const std::vector<std::string>& base_sets,
                std::vector<SceneRun*> runs, const std::filesystem::path& dir, int jobs, bool resume,
                const std::function<void(SceneRun&)>& finished) {
  std::vector<SceneRun*> todo;
  for (SceneRun* r : runs) {
    if (resume) {
      const auto want = canonical_scene(scene, base_sets, *r);
      if (const double t = reusable_time(dir, r->index, want); !std::isnan(t)) {
        r->reused = true;
        r->wall_seconds = t;
        finished(*r);
        continue;
      }
      r->continued = same_scene(run_path(dir, r->index).string() + ".partial", want);
    }
    todo.push_back(r);
  }
  // A continuation that fails (e.g. a restart the driver refuses) is given up: the run starts
  // again from the beginning. Returns whether `r` is finished.
  auto done = [&](SceneRun& r) {
    if (r.continued && r.status != "ok") {
      r.note = "continuing the interrupted run failed (" + r.status + "): run again from the start";
      r.continued = false;
      r.status = "ok";
      return false;
    }
    finished(r);
    if (r.status == "ok") write_time(dir, r.index, r.wall_seconds);
    return true;
  };
  if (jobs <= 1) {
    for (SceneRun* r : todo) {
      do simulate_here(scene, base_sets, *r, dir);
      while (!done(*r));
    }
    return;
  }
  // a pool of `jobs` single-threaded child processes; runs are collected as they finish
  std::map<pid_t, std::pair<SceneRun*, std::chrono::steady_clock::time_point>> running;
  std::size_t next = 0;
  while (next < todo.size() || !running.empty()) {
    while (running.size() < static_cast<std::size_t>(jobs) && next < todo.size()) {
      SceneRun* r = todo[next++];
      running[spawn_simulation(scene, base_sets, *r, dir)] = {r, std::chrono::steady_clock::now()};
    }
    int st = 0;
    const pid_t pid = ::waitpid(-1, &st, 0);
    auto it = running.find(pid);
    if (pid < 0 || it == running.end()) continue;
    SceneRun& r = *it->second.first;
    r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - it->second.second).count();
    running.erase(it);
    collect_simulation(r, dir, st);
    if (!done(r)) todo.push_back(&r);
  }
}

}  // namespace tx::cli
