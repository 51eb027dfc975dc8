// triaxkit export lammps: a scene (or a consolidated state of one of our runs) as a complete
// LAMMPS input folder (docs/lammps-export.md).
//
// Sample runs:
//   triaxkit export lammps sample_data/scenes/tiny_rigid.toml -o tiny_lmp
//   triaxkit export lammps scene.toml --from run.h5 -o lmp_from_run            (the run's consolidated state)
//   triaxkit export lammps --from run.h5 --frame 3 -o lmp_frame3               (the run's own scene)
//   cd tiny_lmp && mpirun -np 2 lmp -in in.triaxkit && triaxkit analyze .
#include <iostream>

#include "cli/options.hpp"
#include "core/error.hpp"
#include "core/run_io.hpp"
#include "exporters/lammps_export.hpp"
#include "sim/scene.hpp"

namespace tx::cli {

int cmd_export(const Args& args) {
  po::options_description opts("export options");
  std::string target, scene_path, out, from;
  long long frame = -1;
  std::vector<std::string> sets;
  opts.add_options()("target", po::value(&target), "what to export for: lammps")(
      "scene", po::value(&scene_path), "scene file (TOML); optional with --from")("out,o", po::value(&out),
                                                                                  "output folder")(
      "from", po::value(&from), "start from a state of this run (.h5) instead of generating the sample")(
      "frame", po::value(&frame), "frame index in --from (default: the consolidated state, the first shear frame)")(
      "set", po::value(&sets)->composing(), "override a scene key: --set section.key=value (repeatable)")(
      "overwrite", "replace an existing output folder");
  po::positional_options_description pos;
  pos.add("target", 1).add("scene", 1);
  po::variables_map vm;
  if (!parse_options(
          "export", args, opts, pos, vm,
          "lammps [<scene.toml>] -o DIR [--from run.h5 [--frame N]] [--set key=value]...",
          "  triaxkit export lammps sample_data/scenes/tiny_rigid.toml -o tiny_lmp\n"
          "  triaxkit export lammps scene.toml --from run.h5 -o lmp_run   (from the run's consolidated state)\n"
          "  cd tiny_lmp && mpirun -np 2 lmp -in in.triaxkit && triaxkit analyze .\n"))
    return 0;
  if (target != "lammps") throw InputError("", "triaxkit export: unknown target '" + target + "' (known: lammps)");
  if (out.empty()) throw InputError("-o", "triaxkit export lammps: an output folder is required (-o DIR)");
  if (frame < -1) throw InputError("--frame", std::to_string(frame) + ": must be >= 0");
  if (vm.count("frame") && from.empty()) throw InputError("--frame", "needs --from RUN.h5");
  sim::Scene scene;
  if (!scene_path.empty()) {
    scene = sim::load_scene(scene_path, sets);
  } else {
    if (from.empty()) throw InputError("", "triaxkit export lammps: give a scene file or --from RUN.h5 (see --help)");
    // the run's own scene; --set overrides of the original run are not in its text
    RunReader reader(from);
    if (reader.meta().scene_text.empty()) throw InputError(from, "the run carries no scene text: give the scene file");
    scene = sim::parse_scene(reader.meta().scene_text, from + " (scene)", sets);
    auto it = reader.meta().provenance.find("scene_canonical");
    if (it != reader.meta().provenance.end()) {
      std::string now;
      for (const auto& [k, v] : scene.canonical) now += k + " = " + v + "\n";
      if (now != it->second)
        throw InputError(from,
                         "the run was made with --set overrides that its scene text does not hold: give the scene "
                         "file and the same --set options");
    }
  }
  exporters::LammpsExportOptions eo;
  eo.out_dir = out;
  if (!from.empty()) eo.from_run = from;
  if (frame >= 0) eo.frame = static_cast<std::size_t>(frame);
  eo.overwrite = vm.count("overwrite") > 0;
  if (!scene_path.empty()) eo.inputs.push_back(scene_path);
  eo.command_line = "triaxkit export";
  for (const std::string& a : args) eo.command_line += " " + a;
  const exporters::LammpsExportSummary s = exporters::export_lammps(scene, eo);
  std::cerr << "exported " << s.grains << " grains"
            << (s.membrane_spheres ? " and " + std::to_string(s.membrane_spheres) + " membrane spheres" : "")
            << " from " << s.source << "\n";
  for (const std::string& n : s.notes) std::cerr << "note: " << n << "\n";
  std::cerr << "run: " << s.run_command << "\n";
  std::cout << s.out_dir.string() << "\n";
  return 0;
}

}  // namespace tx::cli
