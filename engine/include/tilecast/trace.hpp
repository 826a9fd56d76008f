/// @file
/// Frame traces in Chrome's Trace Event format, for chrome://tracing, Perfetto and `tilecast simulate`.
///
/// The file is the JSON object form: {"traceEvents": [...], "displayTimeUnit": "ms", "otherData": {...}}.
/// Each tile-level is one complete event ("ph": "X", "cat": "tile-level") named "L<level> (<x>,<y>)",
/// with ts and dur in microseconds since the frame started, pid 1 and tid = the worker's arena slot;
/// its args carry tile_x, tile_y, level, samples, pixels and sequence, and "fill": true for an empty
/// tile's fill (absent otherwise, and read as false when absent). Metadata events name the process
/// (the frame name) and every worker thread. otherData holds the frame's FrameStats: epoch, totalMs,
/// level0Ms, threads, samples, rays, pixels, tileLevels, emptyTiles, cancelled and the frame name.
///
/// Reading gives back every TaskRecord the writer was given, in file order; times round-trip to well
/// under a nanosecond (they are stored in microseconds as doubles). Events of other categories and
/// metadata events are skipped, so a trace edited or merged by other tools still reads.
///
/// Thread safety: the functions share no state; concurrent calls on different files are fine.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tilecast/frame.hpp"

namespace tilecast {

/// Writes stats.trace (and the frame's totals) to `file`, replacing it. Throws std::runtime_error
/// naming the file if it cannot be created or written; a partly written file may then remain.
void writeChromeTrace(const FrameStats& stats, const std::filesystem::path& file, const std::string& frameName);

/// The tile-level records of a trace written by writeChromeTrace. Throws std::runtime_error naming the
/// file and, for a malformed file, the event and field at fault (e.g. "event 12: 'args.level' is
/// missing").
std::vector<TaskRecord> readChromeTrace(const std::filesystem::path& file);

/// As readChromeTrace, with the frame totals from otherData filled in as well (fields the file lacks
/// stay at their defaults; the tile-level count and pixel total fall back to those of the records).
FrameStats readChromeTraceFrame(const std::filesystem::path& file);

}  // namespace tilecast
