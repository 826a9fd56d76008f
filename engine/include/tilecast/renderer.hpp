// The CPU ray caster.
#pragma once

#include <cstdint>
#include <memory>
#include <string_view>

#include "tilecast/camera.hpp"
#include "tilecast/geometry.hpp"
#include "tilecast/image.hpp"
#include "tilecast/transfer_function.hpp"
#include "tilecast/volume.hpp"

namespace tilecast {

enum class BlendMode {
  Composite,  // emission–absorption, front to back, premultiplied colour
  Mip,        // maximum intensity projection
  MinIp,      // minimum intensity projection
  Average,    // mean value along the ray (length-weighted)
  Xray,       // transmission I = exp(−∫μ ds), drawn as 1 − I (attenuation shown bright)
  Iso,        // first crossing of isoValue, refined between samples, shaded
};

// "composite", "mip", "minip", "average", "xray", "iso"; parseBlendMode throws
// std::invalid_argument naming the known modes for any other name.
const char* toString(BlendMode mode);
BlendMode parseBlendMode(std::string_view name);

struct Lighting {
  double ambient = 0.25;
  double diffuse = 0.7;
  double specular = 0.35;
  double shininess = 24;
};

struct RenderSettings {
  BlendMode mode = BlendMode::Composite;
  double stepMm = 0;  // 0: half the smallest voxel spacing
  bool shade = true;  // composite and iso: Blinn–Phong with a headlight
  Lighting lighting;
  // Composite: stop a ray once its opacity reaches this (1 disables early termination).
  double ertAlpha = 0.99;
  double isoValue = 0;
  Vec3 background{0, 0, 0};
  // MIP, MinIP and average: the data window mapped to black..white (lo == hi: the volume's range).
  ValueRange window{0, 0};
  // X-ray: μ(v) = muPerMm · max(0, (v − muZeroValue) / (range.hi − muZeroValue)), in 1/mm.
  // muZeroValue is the value of zero attenuation (NaN: the volume's minimum).
  double muPerMm = 0.02;
  double muZeroValue = NAN;
  // Composite: skip macrocells the transfer function makes fully transparent. Exact: the samples
  // skipped are those whose opacity would be 0, so the image is the same bit for bit.
  // MIP, MinIP and iso skip cells by their value range in the same way (also exact).
  bool skipEmptySpace = true;
  int macrocellSize = 8;  // voxels per cell edge (2..64)
  // Composite: classify each segment between two samples by the values at both ends (Engel et al.
  // 2001) rather than by its midpoint, with the value taken as linear along the segment. Keeps
  // thin features and steep ramps of the transfer function at large steps.
  bool preIntegrate = false;
  int threads = 0;       // 0: all hardware threads
  int tileSize = 16;     // pixels; the unit of parallel work
};

struct RenderStats {
  double renderMs = 0;
  double setupMs = 0;  // of which the set-up; see FrameStats::setupMs
  std::uint64_t rays = 0;     // rays that met the volume
  std::uint64_t samples = 0;  // volume samples taken (not counting gradient taps)
  int threads = 0;
  int width = 0, height = 0;
};

struct ImageSize {
  int width = 512, height = 512;
};

// Throws std::invalid_argument for bad settings (non-positive size, step, or NaN parameters).
// Thread-safe: any number of renders may share one const Volume. The image does not depend on the
// thread count, bit for bit.
Image render(const Volume& volume, const TransferFunction& tf, const Camera& camera,
             const RenderSettings& settings, ImageSize size, RenderStats* stats = nullptr);

// The reference for error measurements: the same integral in double precision with a step of at
// most 1/16 of the smallest spacing, the exact transfer function, exact trilinear reconstruction, no
// early termination, no skipping. Meant for EXR output and `tilecast diff`; slow by design.
struct ReferenceOptions {
  double stepMm = 0;    // 0: 1/16 of the smallest spacing (or settings.stepMm if smaller)
  double ertAlpha = 1;  // 1: no early termination
};
// With options other than the defaults this is the double-precision path at the given step, the
// "double" side of float-versus-double comparisons, not a reference.
Image renderReference(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                      const RenderSettings& settings, ImageSize size, const ReferenceOptions& options = {});

}  // namespace tilecast
