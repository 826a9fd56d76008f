/// @file
/// Error-controlled sampling: the step and early termination a frame uses for a quality target.
///
/// When RenderSettings leave the step (stepMm 0) or early termination (ertAlpha NaN) to the
/// engine, it chooses them so that the image's PSNR against the reference renderer is at least
/// RenderSettings::qualityDb. The choice depends on the scene's data and transfer functions and on
/// the settings that change the image (mode, shading, lighting, pre-integration, ...), not on the
/// camera, so a frame with a new camera reuses it and every frame of one request samples alike.
///
/// How, in two stages:
/// - for the look (cached with the volume, whatever the camera): probe rays from fixed
///   pseudo-random directions through the volume are traced with the frame's own integrator at
///   candidate steps, from coarse to fine (8 voxels down to 1/16 by factors of 2^(1/4)), and
///   compared with the same rays at a quarter of the step (at most a quarter voxel) without
///   early termination; the first candidate whose root-mean-square colour error over the probes
///   is within the target (with a 1 dB margin) is the starting point;
/// - for the view (every frame): about 1024 of the frame's own pixels, on a regular lattice over
///   the part of the image where the visible voxels project, are judged the same way, starting
///   there: finer steps while they miss the target (with a 1 dB margin, or the estimate's own
///   standard error where that is larger), coarser ones while they meet it and the look's
///   estimate there (carried over to this view) comes within 1 dB of it,
///   then one step between the last rung that meets it and the next (placed where the two rungs'
///   errors, as a power of the step, say the target is met 0.25 dB inside the margin, and taken if
///   its own pixels meet it). Views differ by several dB (a skull seen from the front shows more
///   grazing bone than from the side), which the first stage alone cannot see; the second costs
///   a few per cent of the frame.
/// Early termination starts where what it could leave behind is 12 dB below the target. A ray's
/// last sample takes the rest of its transmission, so ending it earlier errs only by how much what
/// lies beyond differs from that sample's colour. For a scene of one field the look's stage then
/// ends rays earlier, at a transmission of up to 0.03 (so that no pixel loses more), for as long
/// as its probes still meet the target at the chosen step; the view's stage returns to the safe
/// value where its pixels do not. A scene with a dose or structures keeps the safe value: what
/// lies beyond may be a surface.
#pragma once

#include "tilecast/camera.hpp"
#include "tilecast/render_settings.hpp"
#include "tilecast/scene.hpp"

namespace tilecast {

/// What a frame samples with, and why.
struct SamplingChoice {
  double stepMm = 0;
  double ertAlpha = 1;
  /// The PSNR the probes predict for this choice (the look's: over probes that meet the volume; a
  /// view's: over the image, less what its standard error exceeds the 1 dB margin by); +infinity
  /// if no probe differed, 0 when the settings fixed both.
  double predictedPsnrDb = 0;
  bool chosen = false;  ///< false: the settings gave both the step and early termination
  /// True when even the finest step allowed (1/16 of the smallest spacing, or smallestStepMm() when
  /// that is larger: a chosen step obeys the same bounds as a given one) misses the target: then
  /// that step is used, and the prediction says by how much the target is missed.
  bool belowTarget = false;
};

/// The sampling a frame of `scene` with `settings` uses. Cached with the scene's volumes: the
/// first call for a scene and look costs a few hundred probe rays at several steps (milliseconds
/// to tens of milliseconds), later calls nothing. Throws std::invalid_argument as
/// resolveSettings() does. Thread-safe.
SamplingChoice chooseSampling(const Scene& scene, const RenderSettings& settings);

/// The sampling a frame of this view uses: the look's choice checked, and adjusted, on the view's
/// own pixels. What Engine::render() and render() use (FrameStats::stepMm says what it chose).
/// Deterministic: the same request chooses the same on any thread count. Thread-safe.
SamplingChoice chooseSampling(const Scene& scene, const RenderSettings& settings, const Camera& camera,
                              ImageSize size);

}  // namespace tilecast
