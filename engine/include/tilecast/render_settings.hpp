/// @file
/// How a frame is rendered: the blend mode, sampling, shading, skipping, and their defaults.
#pragma once

#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tilecast/geometry.hpp"
#include "tilecast/image.hpp"
#include "tilecast/transfer_function.hpp"
#include "tilecast/volume.hpp"

namespace tilecast {

class Scene;

/// How the samples along a ray become a pixel.
enum class BlendMode {
  Composite,  ///< emission–absorption, front to back, premultiplied colour
  Mip,        ///< maximum intensity projection
  MinIp,      ///< minimum intensity projection
  Average,    ///< mean value along the ray (length-weighted)
  Xray,       ///< transmission I = exp(−∫μ ds), drawn as 1 − I (attenuation shown bright)
  Iso,        ///< first crossing of isoValue, refined between samples, shaded
};

/// "composite", "mip", "minip", "average", "xray", "iso".
const char* toString(BlendMode mode);
/// The mode of a name; throws std::invalid_argument naming the known modes for any other name.
BlendMode parseBlendMode(std::string_view name);

/// Blinn–Phong coefficients of the headlight.
struct Lighting {
  double ambient = 0.25;
  double diffuse = 0.7;
  double specular = 0.35;
  double shininess = 24;
};

/// How a dose field (FieldKind::Dose) is drawn over the anatomy in composite mode: its values,
/// in Gy, classified through a colour map or isodose bands. doseTransferFunction() makes the
/// transfer function these settings stand for; docs/ARCHITECTURE.md ("Scenes and fields") says
/// how it combines with the other fields.
struct DoseRendering {
  enum class Style {
    Colormap,  ///< a continuous colour wash from floorPercent (blue) to 100 % and above (red)
    Isodose,   ///< bands of one colour each, from each of `levels` up to the next
    Surfaces,  ///< a translucent surface at each level, shaded, over the anatomy
  };
  Style style = Style::Isodose;
  /// Colormap: the colours, one of doseColourMapNames(), over floorPercent … 110 % of the
  /// prescription (dose-colour-maps in docs/ARCHITECTURE.md).
  std::string colourMap = "wash";
  /// Colormap: a transfer function over the dose in % of the prescription (its value axis: 100 is
  /// the prescription), colour and opacity, in place of colourMap, opacityPerMm and floorPercent.
  /// None while it has no points.
  TransferFunction transferFunction;
  /// How structures (FieldKind::Structure) are drawn.
  enum class StructureStyle {
    Surfaces,  ///< a translucent shaded shell of surfaceOpacity
    /// Only where the surface is seen edge on: its opacity outlineOpacity(cos θ), θ between the
    /// ray and the surface's normal, in the structure's colour unshaded. Seen from any side, a
    /// structure is outlined along its silhouette and leaves what it encloses in view.
    Outlines,
  };
  StructureStyle structureStyle = StructureStyle::Surfaces;
  /// Isodose and Surfaces: the levels, in % of the prescription, ascending, each in 1..1000
  /// (1..kMaxIsodoseLevels of them; the range the parameter table gives the CLI and protocol).
  std::vector<double> levelsPercent{50, 80, 95, 100, 107};
  /// The prescribed dose the percentages refer to, in Gy; 0: the dose field's maximum.
  double prescriptionGy = 0;
  /// Extinction per mm of dose at and above the prescription (colour map: rising linearly from 0
  /// at floorPercent; bands: every band).
  double opacityPerMm = 0.05;
  /// Colour map: doses below this percentage of the prescription are not drawn.
  double floorPercent = 10;
  /// Surfaces (isodose surfaces, structures): the opacity of each surface a ray crosses, 0..1.
  double surfaceOpacity = 0.3;
  /// Draw the dose only inside the body: where the first field's value is at least bodyValue
  /// (its data units). Bands and the colour map are cut there, isodose surfaces too.
  bool insideBody = false;
  /// NaN: −400 HU (guessHuOffset() − 400) where that lies inside the first field's range, else
  /// 5 % up its range.
  double bodyValue = NAN;
};

/// The most isodose levels a frame draws.
inline constexpr int kMaxIsodoseLevels = 8;

/// The densest dose: 20 per mm leaves 2·10⁻⁹ of the light through a millimetre.
inline constexpr double kMaxDoseOpacityPerMm = 20;

/// "colormap", "isodose", "surfaces".
const char* toString(DoseRendering::Style style);
/// The style of a name; throws std::invalid_argument naming the known styles for any other name.
DoseRendering::Style parseDoseStyle(std::string_view name);
/// "surfaces", "outlines".
const char* toString(DoseRendering::StructureStyle style);
/// The structure style of a name; throws std::invalid_argument naming the known ones otherwise.
DoseRendering::StructureStyle parseStructureStyle(std::string_view name);

/// The dose colour maps DoseRendering::colourMap names: "wash" (blue, cyan, green, yellow, red),
/// "hot" (dark red, red, orange, yellow, white) and "red" (one colour; the opacity shows the dose).
std::span<const std::string_view> doseColourMapNames();
/// The colour map of a name (one of doseColourMapNames()); throws std::invalid_argument naming the
/// known ones for any other name.
std::string_view parseDoseColourMap(std::string_view name);

/// Outlines: the cosine of the angle between ray and surface normal below which a structure's
/// outline is drawn (60°).
inline constexpr double kOutlineCosine = 0.5;
/// An outline's opacity where the ray meets the surface at `cosine` (of the angle to its normal):
/// 1 − |cosine| / kOutlineCosine, 0 from kOutlineCosine on. Opaque where the surface is seen edge
/// on; a sphere of radius R seen orthographically is outlined over its outer 13 % (ρ > 0.866 R).
inline double outlineOpacity(double cosine) { return std::max(0.0, 1 - std::abs(cosine) / kOutlineCosine); }

/// A clip plane in world (LPS) millimetres: the points p with normal·p ≥ offsetMm are kept, the
/// side the normal points to. The normal need not be a unit vector (offsetMm is in its units).
struct ClipPlane {
  Vec3 normal;
  double offsetMm = 0;
};

/// At most this many clip planes a frame.
inline constexpr int kMaxClipPlanes = 6;

/// Everything about how a frame is rendered, except the camera, the image size and the scene.
/// A value type. Zero and NaN mean "the default for the scene" where a field says so;
/// resolveSettings() makes every default concrete and checks every value.
struct RenderSettings {
  BlendMode mode = BlendMode::Composite;
  /// The image quality the engine aims for, as PSNR in dB against the reference renderer: when
  /// the step or early termination is left to it (stepMm 0, ertAlpha NaN), it chooses them for
  /// this target from the scene's data and transfer function (see quality.hpp). 0: no target, the
  /// fixed defaults (half the smallest voxel spacing, early termination at 0.99).
  double qualityDb = 45;
  /// Sample spacing along a ray; 0: chosen for qualityDb. Never below smallestStepMm().
  double stepMm = 0;
  bool shade = true;  ///< composite and iso: Blinn–Phong with a headlight
  Lighting lighting;
  /// Composite: stop a ray once its opacity reaches this (1 disables early termination), the
  /// sample that ends it taking the rest of its transmission (the pixel is opaque); NaN: chosen
  /// for qualityDb.
  double ertAlpha = NAN;
  double isoValue = 0;
  Vec3 background{0, 0, 0};
  /// MIP, MinIP and average: the data window mapped to black..white. Composite: the volume's
  /// range is mapped onto it, i.e. the transfer function's value axis is shifted and scaled so
  /// that what it showed at the range's ends it shows at the window's (a narrower window
  /// compresses the function's features into it). lo == hi: the volume's range, no change.
  ValueRange window{0, 0};
  /// X-ray: μ(v) = muPerMm · max(0, (v − muZeroValue) / (range.hi − muZeroValue)), in 1/mm.
  double muPerMm = 0.02;
  /// X-ray: the value of zero attenuation (NaN: the volume's minimum).
  double muZeroValue = NAN;
  /// Composite: skip macrocells the transfer function makes fully transparent. Exact: the samples
  /// skipped are those whose opacity would be 0, so the image is the same bit for bit.
  /// MIP, MinIP, iso and X-ray skip cells by their value range in the same way (also exact).
  bool skipEmptySpace = true;
  int macrocellSize = 8;  ///< voxels per cell edge (2..64)
  /// Composite: classify each segment between two samples by the values at both ends (Engel et al.
  /// 2001) rather than by its midpoint, with the value taken as linear along the segment. Keeps
  /// thin features and steep ramps of the transfer function at large steps.
  bool preIntegrate = false;
  /// Composite: how the scene's dose fields are drawn.
  DoseRendering dose;
  /// Every mode and every field: only what lies inside the crop box (world LPS mm, lo < hi on
  /// each axis) and on the kept side of every clip plane is drawn; rays start where they enter
  /// that region, so a cut shows the inside as it is there. No crop when `cropped` is false.
  bool cropped = false;
  Bounds3 crop;
  std::vector<ClipPlane> clipPlanes;
  int threads = 0;    ///< one-shot render(): worker threads, 0 for all (an Engine has its own)
  int tileSize = 16;  ///< one-shot render(): pixels per tile, the unit of parallel work
};

/// The smallest step, as a fraction of the smallest voxel spacing. Below it a ray's float
/// parameter can hardly advance (a step of 1e-300 mm is 0 as a float, and the ray never moves);
/// the stability tests use steps of 1/1600 voxel.
inline constexpr double kMinStepVoxels = 1.0 / 4096;
/// A frame's sample budget, per pixel: a ray across the volume's whole diagonal may take at most
/// 2^18 samples (the stability tests take 10^5 through a thin slab). It bounds what any step,
/// given or chosen from a quality target, can make a frame cost: a 128 × 128 frame at most
/// 2^32 samples, under a minute on two cores, where 1e-4 mm on the CT head would be 4 × 10^6
/// samples per ray.
inline constexpr double kMaxSamplesPerPixel = 262144;

/// The smallest step a frame of this grid may use, given or chosen: kMinStepVoxels of its
/// smallest spacing, or what takes kMaxSamplesPerPixel samples across its diagonal, the larger.
double smallestStepMm(const Grid& grid);

/// The checks of resolveSettings() that need neither the scene nor the size: the dose rendering,
/// the crop box and the clip planes. Throws std::invalid_argument naming the field ("crop: X0
/// must be below X1 ..."). Applying parameters runs it too, so a refusal comes before any frame.
void checkDoseAndRegion(const RenderSettings& settings);

/// The settings a frame of `scene` at `size` is rendered with: every value checked and the
/// defaults that do not need the renderer made concrete for the scene's first field (window,
/// muZeroValue; with qualityDb 0 also stepMm and ertAlpha). Under a quality target, stepMm 0 and
/// ertAlpha NaN stay as they are: the frame chooses them when it starts (chooseSampling() in
/// quality.hpp says what it will choose, never below smallestStepMm()). The one place where
/// settings are validated; render(), Engine::render() and the reference renderer all go through
/// it. Throws std::invalid_argument naming the field that is wrong (a size beyond kMaxImageSide,
/// a step below smallestStepMm(), a NaN parameter, composite mode without a transfer function,
/// ...). Thread-safe.
RenderSettings resolveSettings(const RenderSettings& settings, const Scene& scene, ImageSize size);

}  // namespace tilecast
