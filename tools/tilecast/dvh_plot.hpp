// The cumulative DVH plot of `tilecast dvh --plot`.
#pragma once

#include <filesystem>
#include <vector>

#include "tilecast/dvh.hpp"

namespace tilecast::cli {

// Writes a PNG (any format OpenImageIO writes, by extension) with one cumulative curve per
// structure, volume in percent against dose in Gy. Throws std::runtime_error if it cannot write.
void writeDvhPlot(const std::vector<StructureDvh>& dvhs, const std::filesystem::path& file);

}  // namespace tilecast::cli
