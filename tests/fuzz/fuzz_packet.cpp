// libFuzzer target: the tile-message decoder, and every decoded record applied to a frame of the
// message's own geometry, as a viewer would. Anything but a DecodeError (or a frame refused with
// std::invalid_argument) for bad input is a finding.
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>

#include "tilecast/transport/packet.hpp"
#include "tilecast/transport/progressive_image.hpp"

using namespace tilecast::transport;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  DecodeLimits limits;
  limits.maxMessageBytes = 1u << 20;
  limits.maxRecords = 4096;
  Message m;
  try {
    m = decodeMessage(std::span<const std::uint8_t>(data, size), limits);
  } catch (const DecodeError&) {
    return 0;
  }
  try {
    ProgressiveImage image(m.header.epoch, m.header.width, m.header.height, m.header.refinement);
    for (const TileRecord& r : m.records) {
      try {
        image.apply(r, m.header.type == MessageType::Snapshot);
      } catch (const DecodeError&) {
      }
    }
    if (image.width() <= 512 && image.height() <= 512) (void)image.rgba8();
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
