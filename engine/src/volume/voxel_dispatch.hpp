// Calling a template with the native voxel type of a volume, chosen once per call.
#pragma once

#include <cstdint>
#include <utility>

#include "tilecast/volume.hpp"

namespace tilecast::detail {

// f(T{}) with T the C++ type of `type`: u8, i16, u16 or float.
template <class F> decltype(auto) withVoxelType(VoxelType type, F&& f) {
  switch (type) {
    case VoxelType::U8: return std::forward<F>(f)(std::uint8_t{});
    case VoxelType::I16: return std::forward<F>(f)(std::int16_t{});
    case VoxelType::U16: return std::forward<F>(f)(std::uint16_t{});
    case VoxelType::F32: break;
  }
  return std::forward<F>(f)(float{});
}

}  // namespace tilecast::detail
