// triaxkit convert: foreign DEM output -> HDF5 run (streamed, one frame in memory), written
// through the run writer's FrameSink interface (core/frame_sink.hpp).
//
// Sample runs:
//   triaxkit convert dumps/atoms.lammpstrj --pairs dumps/contacts.local -o pack.h5
//   triaxkit convert ../shared/reference/yade/data/walls_linear_N3000 -o walls.h5
//   triaxkit convert atoms.liggghts --pairs pairs.local --walls walls.local --radius 5.5mm
//                    --confining-pressure 60kPa -o cell.h5   (V and p stored in the run)
#include <iostream>

#include "cli/options.hpp"
#include "cli/source.hpp"
#include "cli/xdmf.hpp"
#include "core/error.hpp"
#include "core/frame_sink.hpp"
#include "core/output_path.hpp"
#include "core/run_io.hpp"
#include "corrections/geometry.hpp"

namespace tx::cli {
namespace {

/// Stores the sample the user described into the converted run: per frame the scalars
/// "sample_volume" (and "sample_height" for --height), and their sources in the provenance,
/// so that an analysis of the run file needs no options.
class GeometryStamp : public FrameSource {
 public:
  GeometryStamp(std::unique_ptr<FrameSource> inner, corrections::GeometryOptions geo, std::string name)
      : inner_(std::move(inner)), meta_(inner_->meta()), geo_(std::move(geo)), name_(std::move(name)) {
    pending_ = stamp(inner_->next());
  }
  const RunMeta& meta() const override { return meta_; }
  std::optional<Frame> next() override {
    std::optional<Frame> f = std::move(pending_);
    pending_ = f ? stamp(inner_->next()) : std::nullopt;
    return f;
  }

 private:
  std::optional<Frame> stamp(std::optional<Frame> f) {
    if (!f) return f;
    const corrections::FrameGeometry g = corrections::frame_geometry(
        *f, meta_, geo_, name_ + ": frame " + std::to_string(k_++) + " (step " + std::to_string(f->step) + ")");
    f->scalars["sample_volume"] = g.volume;
    if (g.height_method == "user_height") f->scalars["sample_height"] = g.height;
    if (k_ == 1) {
      meta_.provenance["sample_volume_source"] = g.volume_method + ": " + g.volume_source + " (at conversion)";
      if (g.height_method == "user_height")
        meta_.provenance["sample_height_source"] = g.height_source + " (at conversion)";
    }
    return f;
  }
  std::unique_ptr<FrameSource> inner_;
  RunMeta meta_;
  corrections::GeometryOptions geo_;
  std::string name_;
  std::optional<Frame> pending_;
  std::size_t k_ = 0;
};

}  // namespace

int cmd_convert(const Args& args) {
  po::options_description opts("convert options");
  std::vector<std::string> inputs;
  std::string out;
  RunSourceOptions so;
  opts.add_options()("input", po::value(&inputs)->multitoken(), "dump file(s) or export folder")(
      "out,o", po::value(&out)->required(), "output run file (.h5)")("overwrite", "replace an existing run file")(
      "no-xdmf", "do not write the ParaView .xdmf");
  add_run_source_options(opts, so);
  po::positional_options_description pos;
  pos.add("input", -1);
  po::variables_map vm;
  if (!parse_options(
          "convert", args, opts, pos, vm, "<dump or folder>... -o run.h5 [--format F] [--pairs F...]",
          "  triaxkit convert atoms.lammpstrj --pairs contacts.local -o pack.h5\n"
          "  triaxkit convert ../shared/reference/yade/data/walls_linear_N3000 -o walls.h5\n"
          "  triaxkit convert atoms.liggghts --pairs pairs.local --walls walls.local --radius 5.5mm \\\n"
          "                   --confining-pressure 60kPa -o cell.h5   (sample volume and p stored in the run)\n"))
    return 0;
  if (inputs.empty()) throw InputError("", "triaxkit convert: no input given (see --help)");
  if (so.reader.format.empty() && inputs.size() == 1 && is_run_file(inputs.front()))
    throw InputError(inputs.front(), "already a triaxkit run (convert reads LIGGGHTS/LAMMPS/YADE/generic CSV output)");
  // Before reading anything: the output (and the .xdmf beside it) never replaces an input.
  const std::vector<std::filesystem::path> read = input_files(inputs, so);
  check_output_file(out, "-o");
  check_not_an_input(out, read, "-o");
  if (!vm.count("no-xdmf"))
    check_not_an_input(std::filesystem::path(out).replace_extension(".xdmf"), read, "-o (its .xdmf)");
  if (std::filesystem::exists(out) && !vm.count("overwrite"))
    throw InputError(out, "output exists; choose another name or allow overwriting (--overwrite)");
  std::unique_ptr<FrameSource> src = open_source(inputs, so);
  corrections::GeometryOptions geo;
  geo.sample = sample_geometry(so);
  if (geo.sample.any()) src = std::make_unique<GeometryStamp>(std::move(src), geo, inputs.front());
  RunWriterOptions wo;
  wo.overwrite = vm.count("overwrite") > 0;
  wo.resumable = false;  // a conversion is redone, not continued
  RunWriter run(out, wo);
  FrameSink& sink = run;  // the format's writer is only constructed here: the rest is the sink's calls
  const std::size_t n = copy_frames(*src, sink);
  if (!vm.count("no-xdmf")) write_xdmf(out);
  std::cerr << out << ": " << n << " frames converted\n";
  std::cout << out << "\n";
  return 0;
}

}  // namespace tx::cli
