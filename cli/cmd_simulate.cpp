// triaxkit simulate: scene file -> HDF5 run (consolidation, then shear), with a progress bar.
//
// Sample runs:
//   triaxkit simulate sample_data/scenes/default_sand.toml -o run.h5
//   triaxkit simulate scene.toml -o run.h5 --set loading.confining_pressure=300kPa
//   triaxkit simulate scene.toml -o run.h5 --resume      (continue an interrupted run)
//   triaxkit simulate scene.toml --dry-run               (estimate: steps, memory, time; writes nothing)
//   triaxkit simulate --print-schema                     (every scene key with unit and doc)
#include <cstdio>
#include <iostream>

#include "cli/options.hpp"
#include "cli/xdmf.hpp"
#include "core/error.hpp"
#include "core/output_path.hpp"
#include "sim/driver.hpp"
#include "sim/run_estimate.hpp"
#include "sim/scene.hpp"

namespace tx::cli {

int cmd_simulate(const Args& args) {
  po::options_description opts("simulate options");
  std::string scene_path, out;
  std::vector<std::string> sets;
  opts.add_options()("scene", po::value(&scene_path), "scene file (TOML)")(
      "out,o", po::value(&out), "output run file (.h5); default: <scene name>.h5")(
      "set", po::value(&sets)->composing(), "override a scene key: --set section.key=value (repeatable)")(
      "resume", "continue <out>.partial from its last complete frame")("overwrite", "replace an existing run file")(
      "quiet,q", "no progress bar or warnings")("no-xdmf", "do not write the ParaView .xdmf beside the run")(
      "dry-run",
      "print the estimate (grains, membrane, dt, steps per stage, memory, time at a rate measured in a warm-up "
      "of --warmup-steps) and exit without writing the output")(
      "warmup-steps", po::value<long long>()->default_value(2000),
      "--dry-run: steps of the warm-up that measures the rate")(
      "print-schema", "list every scene key with its unit, range, default and doc, then exit")(
      "threads", po::value<int>(),
      "OpenMP threads (default: numerics.threads, else OMP_NUM_THREADS, else all cores; a resumed run keeps its count "
      "unless given)")(
      "max-memory", po::value<std::string>(),
      "refuse a scene whose estimated memory exceeds this, e.g. 4GB (default: the memory free on the machine)");
  po::positional_options_description pos;
  pos.add("scene", 1);
  po::variables_map vm;
  if (!parse_options("simulate", args, opts, pos, vm,
                     "<scene.toml> [-o run.h5] [--set key=value]... [--resume] [--threads N] [--dry-run]",
                     "  triaxkit simulate sample_data/scenes/default_sand.toml -o run.h5\n"
                     "  triaxkit simulate scene.toml -o run.h5 --set loading.confining_pressure=300kPa\n"
                     "  triaxkit simulate scene.toml -o run.h5 --resume\n"
                     "  triaxkit simulate scene.toml --dry-run\n"))
    return 0;
  if (vm.count("print-schema")) {
    std::cout << sim::scene_schema_text();
    return 0;
  }
  if (scene_path.empty()) throw InputError("", "triaxkit simulate: a scene file is required (see --help)");
  const sim::Scene scene = sim::load_scene(scene_path, sets);
  if (vm.count("dry-run")) {
    sim::SimulationOptions eo;
    if (vm.count("threads")) eo.threads = thread_count(vm["threads"].as<int>());
    if (vm.count("max-memory")) eo.max_memory_bytes = parse_bytes(vm["max-memory"].as<std::string>(), "--max-memory");
    const long long warmup = vm["warmup-steps"].as<long long>();
    if (warmup < 1) throw InputError("--warmup-steps", std::to_string(warmup) + ": expected at least 1 step");
    const sim::RunEstimate e = sim::estimate_run(scene, eo, warmup);
    std::cout << scene_path << ": dry run (nothing written)\n" << e.describe();
    return 0;
  }
  if (out.empty()) out = (scene.name.empty() ? std::string("run") : scene.name) + ".h5";
  check_output_file(out, "-o");
  check_not_an_input(out, {scene_path}, "-o");
  if (!vm.count("no-xdmf") && std::filesystem::path(out).extension() == ".xdmf")
    throw InputError("-o " + out, "the run's ParaView file would be the run itself; name the run .h5");
  if (!vm.count("resume") && !vm.count("overwrite") && std::filesystem::exists(out))
    throw InputError(out, "output exists; choose another name or allow overwriting (--overwrite)");
  if (vm.count("resume") && !std::filesystem::exists(out + ".partial"))
    throw InputError(out + ".partial", "no interrupted run to resume (file does not exist); start without --resume");
  sim::SimulationOptions so;
  so.output = out;
  so.resume = vm.count("resume") > 0;
  so.overwrite = vm.count("overwrite") > 0;
  so.quiet = vm.count("quiet") > 0;
  if (vm.count("threads")) so.threads = thread_count(vm["threads"].as<int>());
  if (vm.count("max-memory")) so.max_memory_bytes = parse_bytes(vm["max-memory"].as<std::string>(), "--max-memory");
  sim::RunSummary s;
  try {
    s = sim::run_simulation(scene, so);
  } catch (const sim::SimulationError& e) {
    // An unstable run is a consequence of the scene's settings: report it as bad input.
    throw InputError(scene_path, std::string("simulation stopped: ") + e.what() + " (frames written so far are in " +
                                     out + ".partial)");
  }
  if (!so.quiet) {
    std::fprintf(stderr,
                 "%s: %zu grains, %lld steps, %zu frames, dt = %.3g s (critical %.3g s: %s), %.1f s wall, %.3g "
                 "particle-steps/s\n",
                 out.c_str(), s.grains, static_cast<long long>(s.steps), s.frames, s.timestep, s.critical_timestep,
                 s.critical_pair.c_str(), s.wall_seconds, s.particle_steps_per_second);
    for (const auto& w : s.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  if (s.finished && !vm.count("no-xdmf")) write_xdmf(out);
  std::cout << out << "\n";
  return 0;
}

}  // namespace tx::cli
