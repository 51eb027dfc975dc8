#pragma once
/// \file YADE exports in the layout of the reference exporter (`yexport.py`, see
/// ../shared/reference/yade/README.md §5): per frame `<tag>_yade.json` plus
/// `<tag>_{particles,contacts,wallcontacts,walls,otherbodies,membrane_nodes,membrane_links,
/// membrane_pfacets}.csv[.gz]`. Frames are ordered by the JSON's `iter`.
///
/// Mapping (YADE applies F = fn + fs to id2 and -F to id1):
/// - particles kind 0 -> grains (res.p = O.forces.f); kind 1 (GridNodes) -> membrane nodes;
/// - contacts -> group (3): body id1, force -(fn+fs), branch b = x2 + shift - x1, point cp;
/// - wallcontacts (isDuplicate == 1 rows are left out: YADE does not apply them) -> group (1)
///   for the platens (JSON platen_ids, or TSC bottom/top walls), group (2) for lateral Box
///   walls and PFacets (other = wall body id, or PFacet index in membrane.facets);
/// - membrane: nodes/links/PFacets -> a faceted MembraneState (the PFacets are the facets,
///   group (2) `other` = the PFacet's index; node radii kept: the grains touch the surface a
///   node radius inside the node centres; the GridConnections as bonds); group (5) = the
///   pressure forces the script added per node, group (6) = links (body id2, force fn+fs on
///   id2, branch x1 - x2), group (4) = clamp reactions of the non-dynamic end rings
///   (-O.forces.f), membrane resultant = O.forces.f of free nodes;
/// - sample geometry (issue 15): walls case, the frame scalar "sample_volume" = the box between
///   the inner faces of the six Box walls (YADE's volume_used); periodic case, "sample_volume" =
///   cell_volume and "sample_height" = the cell length along the axis; membrane case, the
///   membrane's inner surface (corrections/geometry.hpp). p from the export's parameters
///   (membrane.pressure, else |params.conf|). Axis: y for the TSC walls and periodic cases
///   (the reference scripts load along y), z otherwise.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/frame_source.hpp"
#include "readers/reader_options.hpp"

namespace tx::readers {

class YadeCsvSource : public FrameSource {
 public:
  /// \param paths case directories, `<tag>_yade.json` files or `<tag>_particles.csv.gz` files
  YadeCsvSource(const std::vector<std::filesystem::path>& paths, const ReaderOptions& opts);
  ~YadeCsvSource() override;
  const RunMeta& meta() const override;
  std::optional<Frame> next() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Minimal lookup in a flat JSON text: the number after the first `"key":` found at or after
/// `from` (std::string::npos if absent; *pos receives the position after the key).
bool json_number(const std::string& text, const std::string& key, double& value, std::size_t from = 0,
                 std::size_t* pos = nullptr);

}  // namespace tx::readers
