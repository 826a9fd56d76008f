/// @file
/// What a frame shows: a scene of named fields, each a volume on its own grid with its own
/// transfer function.
///
/// A planning view combines an anatomy field (CT or MR), a dose field and a label field
/// (structures), each sampled in world coordinates on its own grid. docs/ARCHITECTURE.md ("Scenes
/// and fields") states how the fields combine per sample: in composite mode every field after the
/// first is sampled at each sample's world position on its own grid and adds its medium to the
/// first's.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tilecast/render_settings.hpp"
#include "tilecast/transfer_function.hpp"
#include "tilecast/volume.hpp"

namespace tilecast {

/// The most fields a scene holds (an anatomy, a dose and a few dozen structures).
inline constexpr int kMaxSceneFields = 48;

/// What a field's values mean, which decides how it is classified and combined.
enum class FieldKind {
  Scalar,  ///< anatomy (CT, MR): classified by its transfer function
  Dose,    ///< absorbed dose in Gy, shown through a colour map over the anatomy
  Labels,  ///< structure masks: bit i of a voxel set inside structure i
  /// One structure's mask: 1 inside, 0 outside (any voxel type). Composite mode draws it as the
  /// surface where its trilinear interpolation crosses 0.5, in Field::colour with
  /// DoseRendering::surfaceOpacity; it adds no medium.
  Structure,
};

/// "scalar", "dose", "labels", "structure".
const char* toString(FieldKind kind);
/// The kind of a name; throws std::invalid_argument naming the known kinds for any other name.
FieldKind parseFieldKind(std::string_view name);

/// One field of a scene. The volume is shared, read-only: never mutate a volume while a scene
/// holds it (derived data such as macrocells is cached with the volume and would go stale).
struct Field {
  std::string name;
  FieldKind kind = FieldKind::Scalar;
  std::shared_ptr<const Volume> volume;
  /// How the field looks. Empty (no points) is allowed where the blend mode needs none (MIP,
  /// MinIP, average, X-ray, iso); composite mode needs one.
  TransferFunction transferFunction;
  /// A Structure's surface colour.
  Vec3 colour{1, 1, 1};
};

/// The default isodose levels of DoseRendering::Style::Isodose and Surfaces, in % of the
/// prescription (DoseRendering::levelsPercent).
inline constexpr double kIsodoseLevelsPercent[] = {50, 80, 95, 100, 107};
/// Their colours: blue, cyan, green, yellow, red.
inline constexpr Vec3 kIsodoseColours[] = {{0, 0.35, 1}, {0, 0.85, 0.9}, {0.1, 0.85, 0.15}, {1, 0.85, 0}, {1, 0.1, 0.05}};
/// The colour of an isodose level: kIsodoseColours at kIsodoseLevelsPercent, linear in the
/// percentage between them, the end colours beyond.
Vec3 isodoseColour(double percent);

/// The share of DoseRendering::opacityPerMm an isodose band from `percent` of the prescription
/// takes: (percent / 100)⁴, so the 50 % band is 1/16 as dense as the 100 % one.
double isodoseDensity(double percent);

/// The transfer function that draws a dose field (values in Gy) as `display` says, with
/// `maxDoseGy` standing for the prescription when display.prescriptionGy is 0. Extinction per mm
/// (unitLengthMm 1):
/// - Colormap: 0 below floorPercent of the prescription, rising linearly to opacityPerMm at 100 %
///   and constant above; colours of display.colourMap at the floor, 40, 70, 100 and 110 % (wash:
///   blue → cyan → green → yellow → red). With display.transferFunction, that function instead,
///   its values in % of the prescription.
/// - Isodose: the band from each of display.levelsPercent to the next is one colour
///   (isodoseColour(): blue, cyan, green, yellow, red at the default levels) and has opacityPerMm × isodoseDensity(level): the outer, lower
///   bands faint enough to see the higher ones inside them. Below the first level nothing is
///   drawn; a dose exactly at a level is in the band above it.
/// - Surfaces: transparent (the dose is drawn by doseSurfaces() instead).
/// Throws std::invalid_argument when there is no positive dose to refer to.
TransferFunction doseTransferFunction(const DoseRendering& display, double maxDoseGy);

/// A surface a composite frame draws where a field's value crosses `value` along a ray, whichever
/// way: a translucent shell of `colour` and opacity `alpha`, shaded with the field's gradient.
struct SurfaceLevel {
  double value = 0;
  Vec3 colour;
  double alpha = 0;
  /// An outline (DoseRendering::StructureStyle::Outlines): the shell's opacity is alpha times
  /// outlineOpacity() of the angle the ray meets it at, its colour unshaded.
  bool outline = false;
};
/// The surfaces of a field in ascending order of value: for a dose in the Surfaces style one per
/// level of settings.dose.levelsPercent, in the isodose bands' colours; for a Structure the one at 0.5
/// (an outline of alpha 1 in the outlines style); none otherwise. Throws like doseTransferFunction() for a dose with nothing to refer to.
std::vector<SurfaceLevel> fieldSurfaces(const Field& field, const RenderSettings& settings);

/// The function a composite frame classifies `field` with: a dose field's from
/// settings.dose (doseTransferFunction over its maximum), any other field's own.
TransferFunction classifyingFunction(const Field& field, const RenderSettings& settings);

/// An ordered set of named fields. A value type: copying a scene copies its transfer functions
/// and shares its volumes. The first field is the primary one: the camera frames its grid and the
/// blend modes that read a single field (MIP, MinIP, average, X-ray, iso) read it.
/// Not synchronised: share a const Scene between threads, or give each thread its own copy.
class Scene {
 public:
  Scene() = default;
  /// The scene of one scalar field, today's single-volume case.
  static Scene single(std::shared_ptr<const Volume> volume, TransferFunction transferFunction = {},
                      std::string name = "volume");

  /// Appends a field and returns it. Throws std::invalid_argument (naming the field) for an
  /// empty name, a name already taken, a missing or empty volume, or one field more than
  /// kMaxSceneFields.
  Field& add(Field field);
  /// Removes the named field; false if there was none.
  bool remove(std::string_view name);

  bool empty() const { return m_fields.empty(); }
  int size() const { return int(m_fields.size()); }
  std::span<const Field> fields() const { return m_fields; }
  std::span<Field> fields() { return m_fields; }
  /// The named field, or nullptr.
  const Field* find(std::string_view name) const;
  Field* find(std::string_view name);
  /// The first field. Precondition: !empty().
  const Field& primary() const { return m_fields.front(); }
  Field& primary() { return m_fields.front(); }

  /// Throws std::invalid_argument naming what is wrong: no field, a field without a volume,
  /// two fields of one name.
  void validate() const;

 private:
  std::vector<Field> m_fields;
};

}  // namespace tilecast
