// What the viewer knows of the volume a server renders, from its `histogram` reply: the value
// histogram the transfer-function editor is drawn over, the range and 0-HU offset the presets
// need, and the grid the camera and the orientation marker are computed from.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "tilecast/render_settings.hpp"
#include "tilecast/transfer_function.hpp"
#include "tilecast/volume.hpp"

namespace tilecast::viewer {

/// A value type.
struct VolumeInfo {
  ValueRange range;
  std::vector<std::uint64_t> counts;
  double huOffset = 0;
  std::string units;
  Grid grid;
  /// The server's frame when it replied: what the editor and the panels start from.
  TransferFunction tf;
  RenderSettings settings;
  /// The scene's fields (the reply's `fields`; none from an older server): name and kind.
  struct FieldInfo {
    std::string name, kind;
  };
  std::vector<FieldInfo> fields;
  bool hasDose() const { return hasField("dose"); }
  bool hasStructures() const { return hasField("structure"); }
  bool hasField(std::string_view kind) const {
    for (const FieldInfo& f : fields)
      if (f.kind == kind) return true;
    return false;
  }

  /// The value at the lower edge of bin b.
  double binValue(double b) const {
    return range.lo + (range.hi - range.lo) * b / double(counts.empty() ? 1 : counts.size());
  }
};

/// Parses a `histogram` reply. Throws std::runtime_error naming the field that is missing or wrong.
VolumeInfo parseVolumeInfo(const nlohmann::json& reply);

}  // namespace tilecast::viewer
