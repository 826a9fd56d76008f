// The control-protocol additions the interactive viewer needs (docs/PROTOCOL.md): the
// `histogram` and `frame_stats` requests. (Its set_params `tile` and `light` are parameters of
// the one table, tilecast/parameters.hpp, validated as every other.) They throw
// std::invalid_argument whose message begins with the field at fault ("bins: ..."), which the
// server turns into an error reply.
#pragma once

#include <nlohmann/json.hpp>

#include "tilecast/engine.hpp"
#include "tilecast/frame.hpp"
#include "tilecast/transfer_function.hpp"
#include "tilecast/volume.hpp"

namespace tilecast::transport {

/// The reply to {"type": "histogram", "bins": N}: the primary volume's value histogram (N bins,
/// default 256, 1..4096), its range and 0-HU offset, the grid the orbit camera frames, and the
/// frame's transfer function and settings, which the editor and panels start from.
nlohmann::json histogramReply(const Volume& volume, const FrameRequest& current, const nlohmann::json& request);

/// The reply to {"type": "frame_stats"}: the engine's statistics of the frame in flight or last
/// rendered (its epoch, done, progress; once done and not cancelled also its render, level-0 and
/// set-up times and the step, early termination and predicted PSNR it used). What the server
/// alone knows and a viewer's statistics show.
nlohmann::json frameStatsReply(const RenderHandle& current);

}  // namespace tilecast::transport
