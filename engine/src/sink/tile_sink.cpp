#include "tilecast/tile_sink.hpp"

namespace tilecast {

// Out of line, so the interface's vtable lives in the library rather than in every user.
TileSink::~TileSink() = default;

}  // namespace tilecast
