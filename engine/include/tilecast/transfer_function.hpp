/// @file
/// Piecewise-linear transfer functions: colour and opacity over the data value.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "tilecast/geometry.hpp"
#include "tilecast/volume.hpp"

namespace tilecast {

class TransferFunctionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A control point of a transfer function's colour.
struct ColourPoint {
  double value;
  Vec3 rgb;  ///< 0..1, not premultiplied
};

/// A control point of a transfer function's opacity.
struct OpacityPoint {
  double value;
  /// Opacity accumulated over unitLengthMm of homogeneous material, 0..1. It is converted to an
  /// extinction coefficient σ = −ln(1 − alpha) / unitLengthMm, so the image keeps its character
  /// whatever the sample step.
  double alpha;
};

/// Colour and opacity are each linear between their points and constant beyond the ends.
/// A value type: cheap to copy, safe to share read-only between threads.
class TransferFunction {
 public:
  TransferFunction() = default;
  /// Throws TransferFunctionError if a list is empty, unsorted, or has values out of range.
  TransferFunction(std::vector<ColourPoint> colour, std::vector<OpacityPoint> opacity,
                   double unitLengthMm = 1.0);

  Vec3 colour(double value) const;
  double alpha(double value) const;           ///< per unitLengthMm
  double sigmaPerMm(double value) const;      ///< extinction coefficient, stable near alpha → 1
  double unitLengthMm() const { return m_unitLengthMm; }
  const std::vector<ColourPoint>& colourPoints() const { return m_colour; }
  const std::vector<OpacityPoint>& opacityPoints() const { return m_opacity; }

  /// The value interval over which the function changes (outside it, it is constant).
  ValueRange domain() const;
  /// The same function with every control value moved by `offset`.
  TransferFunction shifted(double offset) const;

  std::string name;

 private:
  std::vector<ColourPoint> m_colour;
  std::vector<OpacityPoint> m_opacity;
  double m_unitLengthMm = 1.0;
};

/// Named presets. CT presets are defined in Hounsfield units and moved by `huOffset` (the value a
/// volume stores for 0 HU, e.g. 1000 or 1024 for unsigned CT); "grayscale" and "mri" span `range`.
/// Throws TransferFunctionError for an unknown name (the message lists the known ones).
TransferFunction presetTransferFunction(std::string_view name, ValueRange range, double huOffset = 0);
std::vector<std::string> presetNames();

/// What to show when nobody said: ct-bone for CT-like data (16-bit, spanning more than 1500 units),
/// grayscale otherwise.
TransferFunction defaultTransferFunction(const Volume& volume);

/// The stored value of 0 HU for a CT volume: 0 if the data has clearly negative values
/// (already in HU), otherwise 1000 (the common unsigned convention of HU + 1000).
double guessHuOffset(const Volume& volume);

/// JSON: {"unitLengthMm": 1, "colour": [[value, r, g, b], ...], "opacity": [[value, alpha], ...]}
/// ("color" is accepted too; "relative": true means values are fractions of the volume's range).
/// Throws TransferFunctionError naming the file and the field.
TransferFunction loadTransferFunction(const std::filesystem::path& file, ValueRange range);
TransferFunction parseTransferFunction(std::string_view json, ValueRange range,
                                       const std::string& source = "<json>");
/// The JSON parseTransferFunction reads back to an equal function (absolute values, "name" and
/// "unitLengthMm" included; every number printed exactly).
std::string transferFunctionJson(const TransferFunction& tf);

}  // namespace tilecast
