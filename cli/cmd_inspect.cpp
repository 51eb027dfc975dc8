// triaxkit inspect: what a run holds, per frame, and what is absent.
//
// Sample runs:
//   triaxkit inspect sample_data/sample_run.h5
//   triaxkit inspect run.h5 --frames
#include <cstdio>
#include <iostream>
#include <set>

#include "cli/options.hpp"
#include "cli/xdmf.hpp"
#include "core/run_io.hpp"

namespace tx::cli {
namespace {
std::string fmt_g(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}
}  // namespace

int cmd_inspect(const Args& args) {
  po::options_description opts("inspect options");
  std::string run;
  opts.add_options()("run", po::value(&run)->required(), "HDF5 run file")("frames", "list every frame");
  po::positional_options_description pos;
  pos.add("run", 1);
  po::variables_map vm;
  if (!parse_options("inspect", args, opts, pos, vm, "<run.h5> [--frames]",
                     "  triaxkit inspect sample_data/sample_run.h5\n  triaxkit inspect run.h5 --frames\n"))
    return 0;
  RunReader r(run);
  const RunMeta& m = r.meta();
  std::cout << "run:              " << run << "\n"
            << "name:             " << m.name << "\n"
            << "producer:         " << m.producer << " " << m.producer_version << "\n"
            << "lateral boundary: " << m.lateral_boundary << "\n"
            << "H0, D0:           " << m.initial_height * 1e3 << " mm, " << m.initial_diameter * 1e3 << " mm\n"
            << "confining p:      " << m.confining_pressure / 1e3 << " kPa\n"
            << "timestep:         " << (m.timestep > 0 ? fmt_g(m.timestep) + " s" : "unknown") << "\n"
            << "gravity:          " << (m.gravity ? "yes" : "none (no weight term)") << "\n";
  if (m.membrane)
    std::cout << "membrane:         " << m.membrane->model << ", E_m = " << m.membrane->youngs_modulus / 1e6
              << " MPa, nu_m = " << m.membrane->poisson_ratio << ", t_m = " << m.membrane->thickness * 1e3 << " mm\n";
  else
    std::cout << "membrane:         none (no membrane terms)\n";
  std::cout << "frames:           " << r.frame_count() << " complete\n";
  std::set<ForceGroup> seen;
  std::size_t warnings = 0;
  for (std::size_t k = 0; k < r.frame_count(); ++k) {
    const Frame f = r.frame(k);
    for (const auto& [g, fs] : f.groups) seen.insert(g);
    if (vm.count("frames")) {
      std::printf("  frame %4zu  step %10lld  t = %.6g s  %-13s grains %zu", k, static_cast<long long>(f.step), f.time,
                  std::string(stage_name(f.stage)).c_str(), f.grains.size());
      for (const auto& [g, fs] : f.groups) std::printf("  %s %zu", std::string(group_name(g)).c_str(), fs.size());
      std::printf("\n");
    }
    if (auto it = f.scalars.find("inertial_number"); it != f.scalars.end() && it->second > 1e-3) {
      if (warnings++ < 5)
        std::cout << "warning: frame " << k << ": inertial number " << it->second << " > 1e-3 (not quasi-static)\n";
    }
  }
  std::cout << "force groups:\n";
  for (ForceGroup g : kAllGroups)
    std::cout << "  (" << static_cast<int>(g) << ") " << group_name(g) << std::string(18 - group_name(g).size(), ' ')
              << (seen.count(g) ? "present" : "absent") << "\n";
  return 0;
}

int cmd_xdmf(const Args& args) {
  po::options_description opts("xdmf options");
  std::string run, out;
  opts.add_options()("run", po::value(&run)->required(), "HDF5 run file")("out,o", po::value(&out),
                                                                          "output .xdmf (default: beside the run)");
  po::positional_options_description pos;
  pos.add("run", 1);
  po::variables_map vm;
  if (!parse_options("xdmf", args, opts, pos, vm, "<run.h5> [-o run.xdmf]", "  triaxkit xdmf run.h5\n")) return 0;
  std::cout << write_xdmf(run, out).string() << "\n";
  return 0;
}

}  // namespace tx::cli
