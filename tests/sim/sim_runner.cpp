// tx_sim_run: runs a scene with run_simulation (for the slow tests: SIGKILL and --resume).
// Usage: tx_sim_run SCENE OUTPUT [--resume] [--kill-after-frames K] [--max-steps N] [--set key=value]...
// (--max-steps: stop after step N without finishing the file; rate comparisons with LAMMPS, issue 21)
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "sim/driver.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr
        << "usage: tx_sim_run SCENE OUTPUT [--resume] [--kill-after-frames K] [--max-steps N] [--set key=value]...\n";
    return 2;
  }
  std::vector<std::string> sets;
  tx::sim::SimulationOptions o;
  o.output = argv[2];
  o.quiet = true;
  long kill_after = -1;
  for (int i = 3; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--resume")
      o.resume = true;
    else if (a == "--kill-after-frames" && i + 1 < argc)
      kill_after = std::atol(argv[++i]);
    else if (a == "--set" && i + 1 < argc)
      sets.emplace_back(argv[++i]);
    else if (a == "--max-steps" && i + 1 < argc)
      o.max_steps = std::atoll(argv[++i]);
    else if (a == "--progress")
      o.quiet = false;
    else {
      std::cerr << "tx_sim_run: unknown argument " << a << "\n";
      return 2;
    }
  }
  if (kill_after > 0)
    o.on_frame = [kill_after](std::size_t frames) {
      if (static_cast<long>(frames) == kill_after) std::raise(SIGKILL);
    };
  try {
    const tx::sim::Scene s = tx::sim::load_scene(argv[1], sets);
    const tx::sim::RunSummary r = tx::sim::run_simulation(s, o);
    std::cout << "grains " << r.grains << " steps " << r.steps << " threads " << r.threads << " frames " << r.frames
              << " dt " << r.timestep << " critical " << r.critical_timestep << " (" << r.critical_pair << ")"
              << " wall_s " << r.wall_seconds << " particle_steps_per_s " << r.particle_steps_per_second << " p_err "
              << r.consolidated_pressure_error << " top_err " << r.consolidated_top_stress_error << " eps_a "
              << r.final_axial_strain << " I_max " << r.max_inertial_number << " generation_steps "
              << r.generation_steps << " generation_s " << r.generation_seconds << " generated_e "
              << r.generated_void_ratio << "\n";
    for (const std::string& w : r.warnings) std::cout << "warning: " << w << "\n";
    return r.finished ? 0 : 3;
  } catch (const tx::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
