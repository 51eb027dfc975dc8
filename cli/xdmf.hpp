#pragma once
/// \file ParaView output: an XDMF 3 file beside an HDF5 run that references its datasets
/// (no copy), so ParaView's Xdmf3 reader opens grains (points with radius, velocity, force)
/// and the membrane (triangles, or spheres for a bonded lattice) as a time series.
#include <filesystem>

namespace tx::cli {

/// Writes `<run>.xdmf` (or `out` if given) for every complete frame of the run; returns its path.
std::filesystem::path write_xdmf(const std::filesystem::path& run, const std::filesystem::path& out = {});

}  // namespace tx::cli
