#include "cli/xdmf.hpp"

#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/output_path.hpp"
#include "core/run_io.hpp"

namespace tx::cli {
namespace {

std::string item(const std::string& file, const std::string& path, std::size_t rows, int cols, bool is_int = false,
                 int precision = 8) {
  std::ostringstream s;
  s << "<DataItem Format=\"HDF\" NumberType=\"" << (is_int ? "Int" : "Float") << "\" Precision=\"" << precision
    << "\" Dimensions=\"" << rows;
  if (cols > 0) s << " " << cols;
  s << "\">" << file << ":" << path << "</DataItem>";
  return s.str();
}

}  // namespace

std::filesystem::path write_xdmf(const std::filesystem::path& run, const std::filesystem::path& out_arg) {
  std::filesystem::path out = out_arg;
  if (out.empty()) out = std::filesystem::path(run).replace_extension(".xdmf");
  check_output_file(out, "-o");
  check_not_an_input(out, {run}, "-o");  // `xdmf run.xdmf` or `-o run.h5` would replace the run
  RunReader reader(run);
  // Dataset paths are relative to the XDMF file's folder, so the pair can be moved together.
  const std::string h5 =
      std::filesystem::relative(std::filesystem::absolute(run), std::filesystem::absolute(out).parent_path()).string();
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n"
    << "<Grid Name=\"" << reader.meta().name << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < reader.frame_count(); ++k) {
    const Frame f = reader.frame(k);
    const std::string base = "/frames/" + std::to_string(k);
    const std::size_t n = f.grains.size();
    x << " <Grid Name=\"frame_" << k << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "  <Time Value=\"" << f.time << "\"/>\n"
      << "  <Grid Name=\"grains\" GridType=\"Uniform\">\n"
      << "   <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" NodesPerElement=\"1\"/>\n"
      << "   <Geometry GeometryType=\"XYZ\">" << item(h5, base + "/grains/position", n, 3) << "</Geometry>\n"
      << "   <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">"
      << item(h5, base + "/grains/radius", n, 0) << "</Attribute>\n";
    if (f.grains.velocity.cols())
      x << "   <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">"
        << item(h5, base + "/grains/velocity", n, 3) << "</Attribute>\n";
    if (f.grain_resultant)
      x << "   <Attribute Name=\"force\" AttributeType=\"Vector\" Center=\"Node\">"
        << item(h5, base + "/grains/resultant", n, 3) << "</Attribute>\n";
    x << "  </Grid>\n";
    if (f.membrane) {
      const MembraneState& m = *f.membrane;
      const std::size_t nm = m.node_count();
      const bool triangles = m.facets.cols() > 0;
      x << "  <Grid Name=\"membrane\" GridType=\"Uniform\">\n";
      if (triangles)
        x << "   <Topology TopologyType=\"Triangle\" NumberOfElements=\"" << m.facets.cols() << "\">"
          << item(h5, base + "/membrane/facets", static_cast<std::size_t>(m.facets.cols()), 3, true) << "</Topology>\n";
      else
        x << "   <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << nm << "\" NodesPerElement=\"1\"/>\n";
      x << "   <Geometry GeometryType=\"XYZ\">" << item(h5, base + "/membrane/node_position", nm, 3) << "</Geometry>\n";
      if (m.node_radius.size())
        x << "   <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">"
          << item(h5, base + "/membrane/node_radius", nm, 0) << "</Attribute>\n";
      if (m.node_velocity.cols())
        x << "   <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">"
          << item(h5, base + "/membrane/node_velocity", nm, 3) << "</Attribute>\n";
      if (f.membrane_resultant)
        x << "   <Attribute Name=\"force\" AttributeType=\"Vector\" Center=\"Node\">"
          << item(h5, base + "/membrane/resultant", nm, 3) << "</Attribute>\n";
      if (!m.node_ring.empty())
        x << "   <Attribute Name=\"ring\" AttributeType=\"Scalar\" Center=\"Node\">"
          << item(h5, base + "/membrane/node_ring", nm, 0, true, 1) << "</Attribute>\n";
      x << "  </Grid>\n";
    }
    x << " </Grid>\n";
  }
  x << "</Grid>\n</Domain>\n</Xdmf>\n";
  std::filesystem::path tmp = out;
  tmp += ".partial";
  {
    std::ofstream o(tmp);
    if (!o) throw InputError(out.string(), "cannot open for writing");
    o << x.str();
    if (!o) throw InputError(out.string(), "write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, out, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(tmp, ec);
    throw InputError(out.string(), "cannot write the XDMF file: " + why);
  }
  return out;
}

}  // namespace tx::cli
