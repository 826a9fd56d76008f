// Stored values and a linear rescale (DICOM RescaleSlope/Intercept, NIfTI scl_slope/scl_inter)
// turned into a volume, shared by the DICOM and NIfTI loaders.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "io/io_util.hpp"

namespace tilecast::io {

struct Rescale {
  double slope = 1, intercept = 0;
  bool identity() const { return slope == 1 && intercept == 0; }
};

// Stored values of one element type, each slice with its own rescale (perSlice holds one entry
// per slice, or one for all), turned into a volume of the narrowest type that holds every
// result: the stored type, mapped as the other loaders map it (int8 → i16, wider → f32), when
// every rescale is the identity; i16 when the stored type is an integer, every slope and
// intercept is an integer and every result fits in int16 (CT in HU); f32 otherwise.
// Checks the result against options.maxBytes before allocating; sets the value range.
Volume rescaledVolume(std::span<const std::byte> stored, ElementType type, const Grid& grid,
                      std::span<const Rescale> perSlice, const LoadOptions& options, const fs::path& blame);

// Throws VolumeError(blame, field) unless count × bytesEach fits in options.maxBytes (and in 63 bits).
std::uint64_t checkAllocation(std::uint64_t count, std::size_t bytesEach, const LoadOptions& options,
                              const fs::path& blame, const std::string& field, const std::string& what);

}  // namespace tilecast::io
