#include "tilecast/parameters.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "tilecast/transfer_function.hpp"

namespace tilecast {

namespace {

using T = ParameterType;
using R = ParameterRequest;
constexpr ModeMask kComposite = modeBit(BlendMode::Composite);
constexpr ModeMask kIso = modeBit(BlendMode::Iso);
constexpr ModeMask kXray = modeBit(BlendMode::Xray);
constexpr ModeMask kWindowed =
    kComposite | modeBit(BlendMode::Mip) | modeBit(BlendMode::MinIp) | modeBit(BlendMode::Average);
// Data values (iso, window, ...) go to float in the renderer; this keeps them far inside its range.
constexpr double kDataLimit = 1e30;
constexpr double kWorldLimitMm = 1e6;  // a kilometre: any scene in mm is far smaller

// The one table. Ranges are those a frame can be rendered with; rules that depend on the volume
// (the smallest step) or on several parameters (levels and tile) are checked where they apply.
const ParameterDescription kParameters[] = {
    // set_params: how the frame is rendered
    {.name = "mode", .option = "mode", .type = T::Choice, .choices = "composite|mip|minip|average|xray|iso",
     .defaultValue = "composite", .help = "How the samples along a ray become a pixel"},
    {.name = "iso", .option = "iso", .modes = kIso, .min = -kDataLimit, .max = kDataLimit,
     .defaultValue = "(middle of the data range)", .help = "Isosurface value, in data units"},
    {.name = "step", .option = "step", .min = 0, .max = 1000, .unit = "mm",
     .defaultValue = "0",
     .help = "Sample spacing along a ray; 0: chosen for the quality target. Never below 1/4096 of the smallest "
             "voxel spacing nor so small that a ray across the volume takes over 2^18 samples"},
    {.name = "quality", .option = "quality", .min = 0, .max = 80, .unit = "dB", .defaultValue = "45",
     .help = "Target PSNR against the reference renderer, 20..80; the step and early termination left open "
             "(step 0, ert auto) are chosen for it. 0: no target, half the smallest spacing and ert 0.99"},
    {.name = "shade", .option = "shade", .type = T::Flag, .modes = kComposite | kIso, .defaultValue = "on",
     .help = "Blinn-Phong shading with a headlight"},
    {.name = "light", .option = "light", .type = T::Numbers, .modes = kComposite | kIso, .min = 0, .max = 256,
     .count = 4, .defaultValue = "0.25,0.7,0.35,24",
     .help = "Lighting: ambient, diffuse, specular (each 0..1) and shininess (0..256)"},
    {.name = "ert", .option = "ert", .type = T::NumberOrAuto, .modes = kComposite, .min = 0.001, .max = 1,
     .defaultValue = "auto",
     .help = "Early ray termination at this opacity, the sample that ends a ray taking the rest of its "
             "transmission (1 disables it; auto: chosen for the quality target)"},
    {.name = "preintegrate", .option = "preintegrate", .type = T::Flag, .modes = kComposite, .defaultValue = "off",
     .help = "Pre-integrated classification: each segment by the values at both ends"},
    {.name = "skip", .option = "skip", .type = T::Flag, .defaultValue = "on",
     .help = "Empty-space skipping (exact: the image does not change)"},
    {.name = "macrocell", .option = "macrocell", .type = T::Integer, .min = 2, .max = 64, .unit = "voxels",
     .defaultValue = "8", .help = "Empty-space skipping: cell edge"},
    {.name = "background", .option = "background", .type = T::Numbers, .min = 0, .max = 1, .count = 3,
     .defaultValue = "0,0,0", .help = "Background colour R,G,B"},
    {.name = "window", .option = "window", .type = T::Numbers, .modes = kWindowed, .min = -kDataLimit,
     .max = kDataLimit, .count = 2, .defaultValue = "(the data range)",
     .help = "Data window LO,HI (LO < HI): MIP, MinIP and average map it to black..white; composite "
             "maps the data range onto it, shifting and scaling the transfer function's value axis"},
    {.name = "mu", .option = "mu", .modes = kXray, .min = 0, .max = 100, .unit = "1/mm", .defaultValue = "0.02",
     .help = "X-ray: attenuation of the densest voxel"},
    {.name = "muZero", .option = "mu-zero", .modes = kXray, .min = -kDataLimit, .max = kDataLimit,
     .defaultValue = "(the data minimum)", .help = "X-ray: the data value of zero attenuation"},
    {.name = "doseStyle", .option = "dose-style", .type = T::Choice, .modes = kComposite,
     .choices = "isodose|colormap|surfaces", .defaultValue = "isodose",
     .help = "A dose field: isodose bands from 50, 80, 95, 100 and 107 % of the prescription, a "
             "continuous colour map, or translucent shaded isodose surfaces at those levels"},
    {.name = "prescription", .option = "prescription", .modes = kComposite, .min = 0, .max = 1e4, .unit = "Gy",
     .defaultValue = "0", .help = "A dose field: the prescribed dose its percentages refer to (0: its maximum)"},
    {.name = "doseOpacity", .option = "dose-opacity", .modes = kComposite, .min = 0, .max = kMaxDoseOpacityPerMm,
     .unit = "1/mm", .defaultValue = "0.05",
     .help = "A dose field: extinction at the prescription (bands: times (level/100)^4; colour map: rising "
             "from 0 at the floor)"},
    {.name = "doseTf", .option = "dose-tf", .type = T::TransferFunction, .modes = kComposite,
     .choices = "wash|hot|red", .defaultValue = "wash",
     .help = "A dose field, colour map: wash (blue, cyan, green, yellow, red), hot (dark red to white), red (one "
             "colour), or a transfer function over the dose in % of the prescription, colour and opacity (JSON: "
             "an object; command line: a .json file), in place of doseOpacity and doseFloor"},
    {.name = "doseFloor", .option = "dose-floor", .modes = kComposite, .min = 0, .max = 99, .unit = "%",
     .defaultValue = "10", .help = "A dose field, colour map: doses below this share of the prescription are "
                                   "not drawn"},
    {.name = "doseInBody", .option = "dose-in-body", .type = T::Flag, .modes = kComposite, .defaultValue = "off",
     .help = "A dose field: drawn only inside the body, where the first field's value is at least bodyValue"},
    {.name = "bodyValue", .option = "body-value", .type = T::NumberOrAuto, .modes = kComposite, .min = -kDataLimit,
     .max = kDataLimit, .defaultValue = "auto",
     .help = "doseInBody: the first field's value at the skin, in its data units (auto: -400 HU for CT data, else "
             "5 % up its range)"},
    {.name = "isodose", .option = "isodose", .type = T::NumberList, .modes = kComposite, .min = 1, .max = 1000,
     .count = kMaxIsodoseLevels, .unit = "%", .defaultValue = "50,80,95,100,107",
     .help = "A dose field, isodose bands and surfaces: the levels in % of the prescription, ascending, up to 8"},
    {.name = "surfaceOpacity", .option = "surface-opacity", .modes = kComposite, .min = 0, .max = 1,
     .defaultValue = "0.3",
     .help = "Isodose surfaces (dose style surfaces) and structures: the opacity of each surface a ray crosses"},
    {.name = "structureStyle", .option = "structure-style", .type = T::Choice, .modes = kComposite,
     .choices = "surfaces|outlines", .defaultValue = "surfaces",
     .help = "Structures: translucent shaded surfaces (surfaceOpacity), or outlines, drawn only where the surface is "
             "seen edge on (opaque at its silhouette, fading to nothing where the ray meets it at 60 degrees from its "
             "normal)"},
    {.name = "crop", .option = "crop", .type = T::OptionalNumbers, .min = -kWorldLimitMm, .max = kWorldLimitMm,
     .count = 6, .unit = "mm", .defaultValue = "none",
     .help = "Crop box X0,X1,Y0,Y1,Z0,Z1 in world (LPS) coordinates, X0 < X1 and so on: only what lies inside "
             "it is drawn, in every field (JSON: 6 numbers, [] for none)"},
    {.name = "clip", .option = "clip", .type = T::NumberLists, .min = -kWorldLimitMm, .max = kWorldLimitMm,
     .count = 4, .maxLists = kMaxClipPlanes, .unit = "mm", .defaultValue = "none",
     .help = "Clip plane NX,NY,NZ,D in world (LPS) coordinates: keeps the points p with N.p >= D, the side the "
             "normal points to, in every field; up to 6, the option repeated (JSON: an array of [NX,NY,NZ,D], [] "
             "for none)"},
    {.name = "size", .option = "size", .type = T::Numbers, .min = 1, .max = kMaxImageSide, .count = 2,
     .integer = true, .separator = 'x', .unit = "pixels", .defaultValue = "512x512",
     .help = "Image size WIDTHxHEIGHT (JSON: [width, height])"},
    {.name = "levels", .option = "levels", .type = T::Integer, .min = 1, .max = 8, .defaultValue = "5",
     .help = "Refinement levels L: tiles of 2^(L-1) pixels refined coarse to fine (1: one pass)"},
    {.name = "tile", .option = "tile", .type = T::Integer, .min = 1, .max = 256, .unit = "pixels",
     .defaultValue = "(2^(levels-1); 16 for one level)",
     .help = "Tile size: alone a power of two up to 128 that sets levels = log2(tile) + 1; with levels a "
             "multiple of 2^(levels-1)"},
    {.name = "scheduler", .option = "scheduler", .type = T::Choice, .choices = "flowgraph|queues|levels",
     .defaultValue = "flowgraph", .help = "How tile-levels are spread over the threads"},
    {.name = "layout", .option = "layout", .type = T::Choice, .choices = "linear|blocked", .defaultValue = "linear",
     .help = "Voxel layout"},
    {.name = "blockSize", .option = "block-size", .type = T::Integer, .min = 2, .max = 32, .unit = "voxels",
     .defaultValue = "8", .help = "Blocked layout: block edge"},
    // set_transfer_function
    {.name = "tf", .option = "tf", .type = T::TransferFunction, .request = R::TransferFunction,
     .modes = kComposite | kIso, .defaultValue = "auto",
     .help = "Transfer function: a preset, auto (ct-bone for CT-like data, else grayscale), or a function "
             "(JSON: an object; command line: a .json file)"},
    {.name = "huOffset", .option = "hu-offset", .type = T::NumberOrAuto, .request = R::TransferFunction,
     .modes = kComposite | kIso, .min = -1e6, .max = 1e6, .defaultValue = "auto",
     .help = "CT presets: the stored value of 0 HU (auto: 0 for data with negative values, else 1000)"},
    // set_camera
    {.name = "azimuth", .option = "azimuth", .request = R::Camera, .min = -3600, .max = 3600, .unit = "deg",
     .defaultValue = "0", .help = "Orbit camera: degrees about the volume's up axis"},
    {.name = "elevation", .option = "elevation", .request = R::Camera, .min = -180, .max = 180, .unit = "deg",
     .defaultValue = "0",
     .help = "Orbit camera: degrees above the default view (beyond 90 over the top, as the viewer tumbles)"},
    {.name = "zoom", .option = "zoom", .request = R::Camera, .min = 0.01, .max = 100, .defaultValue = "1.3",
     .help = "Orbit camera: 1 fits the volume's bounding sphere, 2 is twice as large"},
    {.name = "eye", .option = "eye", .type = T::Numbers, .request = R::Camera, .min = -kWorldLimitMm,
     .max = kWorldLimitMm, .count = 3, .unit = "mm", .help = "Look-at camera: eye position X,Y,Z"},
    {.name = "lookAt", .option = "look-at", .type = T::Numbers, .request = R::Camera, .min = -kWorldLimitMm,
     .max = kWorldLimitMm, .count = 3, .unit = "mm", .help = "Look-at camera: the point looked at X,Y,Z"},
    {.name = "up", .option = "up", .type = T::Numbers, .request = R::Camera, .min = -kWorldLimitMm,
     .max = kWorldLimitMm, .count = 3, .defaultValue = "(the volume's up direction)",
     .help = "Look-at camera: up vector X,Y,Z"},
    {.name = "ortho", .option = "ortho", .type = T::Flag, .request = R::Camera, .bare = true, .defaultValue = "off",
     .help = "Orthographic projection"},
    {.name = "fov", .option = "fov", .request = R::Camera, .min = 0.01, .max = 170, .unit = "deg", .defaultValue = "30",
     .help = "Perspective: vertical field of view; orthographic look-at: sets the view height at the look-at point"},
};

// nlohmann's message without its "[json.exception.parse_error.N] " prefix: "parse error at line 1,
// column 13: number overflow parsing '1e400'".
std::string jsonParseReason(std::string_view what) {
  const std::size_t end = what.find("] ");
  std::string reason(end == std::string_view::npos ? what : what.substr(end + 2));
  return reason.size() > 120 ? reason.substr(0, 117) + "..." : reason;
}

// A JSON value as a short text for messages (a request may carry a long string).
std::string shown(const nlohmann::json& j) {
  std::string s = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

std::string inQuotes(std::string_view text) {
  return "'" + std::string(text.size() > 40 ? text.substr(0, 37) : text) + (text.size() > 40 ? "...'" : "'");
}

std::string numberText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string rangeText(const ParameterDescription& p) {
  return numberText(p.min) + ".." + numberText(p.max) + (p.unit.empty() ? "" : " " + std::string(p.unit));
}

bool isChoice(const ParameterDescription& p, std::string_view text) {
  std::string_view rest = p.choices;
  while (!rest.empty()) {
    const std::size_t bar = rest.find('|');
    if (rest.substr(0, bar) == text) return true;
    if (bar == std::string_view::npos) break;
    rest.remove_prefix(bar + 1);
  }
  return false;
}

std::string choicesText(const ParameterDescription& p) {
  std::string out(p.choices);
  std::replace(out.begin(), out.end(), '|', ',');
  return out;
}

// A TransferFunction parameter's presets: its choices, or (without any) auto and the volume presets.
bool isPreset(const ParameterDescription& p, std::string_view text) {
  if (!p.choices.empty()) return isChoice(p, text);
  if (text == "auto") return true;
  for (const std::string& n : presetNames())
    if (n == text) return true;
  return false;
}

std::string presetsText(const ParameterDescription& p) {
  std::string out = "auto";
  if (!p.choices.empty()) {
    out = choicesText(p);
    for (std::size_t at = out.find(','); at != std::string::npos; at = out.find(',', at + 2)) out.insert(at + 1, " ");
    return out;
  }
  for (const std::string& n : presetNames()) out += ", " + n;
  return out;
}

// Checks one number against its description; `what` names it in messages ("" or "value 2 ").
double checked(const ParameterDescription& p, double v, bool integer, const std::string& what) {
  if (!std::isfinite(v)) throw ParameterError(std::string(p.name), what + "must be a finite number");
  if (v < p.min || v > p.max)
    throw ParameterError(std::string(p.name), what + "must be in " + rangeText(p) + ", got " + numberText(v));
  if (integer && v != std::floor(v)) throw ParameterError(std::string(p.name), what + "must be a whole number");
  return v;
}

// What the command line loads beside INPUT; parsed by the commands themselves (tools/tilecast).
const ParameterDescription kInputParameters[] = {
    {.name = "series", .option = "series", .type = T::Text, .request = R::Input,
     .defaultValue = "(the folder's only series)",
     .help = "SeriesInstanceUID to load from a DICOM folder holding several series (tilecast info lists them)"},
    {.name = "dose", .option = "dose", .type = T::Text, .request = R::Input, .unit = "file",
     .help = "Dose volume in Gy drawn over INPUT on its own grid (RTDOSE .dcm, .nrrd, .nii, ...); see doseStyle, "
             "prescription, doseOpacity"},
    {.name = "structures", .option = "structures", .type = T::Text, .request = R::Input, .unit = "file",
     .help = "Structures drawn over INPUT, each in its colour (see structureStyle, surfaceOpacity): a bit-mask "
             "volume (bit i = structure i), a label volume with labels, or an RTSTRUCT (rasterised on INPUT's grid)"},
    {.name = "names", .option = "names", .type = T::Text, .request = R::Input, .defaultValue = "(every structure)",
     .help = "structures: comma-separated names of bits 0, 1, ... (bit mask), of labels 1, 2, ... (labels), or the "
             "ROIs of an RTSTRUCT to draw"},
    {.name = "labels", .option = "labels", .type = T::Flag, .request = R::Input, .bare = true, .defaultValue = "off",
     .help = "structures holds labels (value v > 0 = structure v)"},
    {.name = "allowFrameMismatch", .option = "allow-frame-mismatch", .type = T::Flag, .request = R::Input,
     .bare = true, .defaultValue = "off",
     .help = "Draw the dose and structures even if their FrameOfReferenceUID differs from INPUT's (you vouch that "
             "they share one patient space)"},
    {.name = "rawDims", .option = "raw-dims", .type = T::Numbers, .request = R::Input, .min = 1, .max = 1e9,
     .count = 3, .integer = true, .separator = 'x', .unit = "voxels",
     .help = "Raw input: voxel counts NXxNYxNZ (makes INPUT a headerless raw file)"},
    {.name = "rawType", .option = "raw-type", .type = T::Choice, .request = R::Input, .choices = "u8|i16|u16|f32",
     .help = "Raw input: voxel type"},
    {.name = "rawSpacing", .option = "raw-spacing", .type = T::Numbers, .request = R::Input, .min = 1e-6, .max = 1e6,
     .count = 3, .unit = "mm", .defaultValue = "1,1,1", .help = "Raw input: spacing SX,SY,SZ"},
    {.name = "rawEndian", .option = "raw-endian", .type = T::Choice, .request = R::Input, .choices = "little|big",
     .defaultValue = "little", .help = "Raw input: byte order"},
    {.name = "rawOffset", .option = "raw-offset", .type = T::Integer, .request = R::Input, .min = 0, .max = 1e15,
     .unit = "bytes", .defaultValue = "0", .help = "Raw input: bytes to skip before the voxels"},
};

const char* expectation(const ParameterDescription& p) {
  switch (p.type) {
    case T::Flag: return "true or false";
    case T::Number: return "a number";
    case T::Integer: return "a whole number";
    case T::Choice: return "a string";
    case T::Numbers: return "an array of numbers";
    case T::NumberOrAuto: return "a number or \"auto\"";
    case T::OptionalNumbers: return "an array of numbers, or []";
    case T::NumberList: return "an array of numbers";
    case T::NumberLists: return "an array of arrays of numbers";
    case T::TransferFunction: return "a preset name or a transfer-function object";
    case T::Text: return "a string";
  }
  return "?";
}

ParameterValue fromJsonValue(const ParameterDescription& p, const nlohmann::json& j) {
  const std::string name(p.name);
  auto wrongType = [&] { return ParameterError(name, std::string("expected ") + expectation(p) + ", got " + shown(j)); };
  ParameterValue v;
  switch (p.type) {
    case T::Flag:
      if (!j.is_boolean()) throw wrongType();
      v.flag = j.get<bool>();
      break;
    case T::Number:
    case T::Integer:
      if (!j.is_number()) throw wrongType();
      v.numbers = {checked(p, j.get<double>(), p.type == T::Integer, "")};
      break;
    case T::NumberOrAuto:
      if (j.is_string() && j.get<std::string>() == "auto") v.numbers = {NAN};
      else if (j.is_number()) v.numbers = {checked(p, j.get<double>(), false, "")};
      else throw wrongType();
      break;
    case T::Choice:
      if (!j.is_string()) throw wrongType();
      v.text = j.get<std::string>();
      if (!isChoice(p, v.text)) throw ParameterError(name, "expected one of " + choicesText(p) + ", got " + shown(j));
      break;
    case T::Numbers:
    case T::OptionalNumbers: {
      const bool optional = p.type == T::OptionalNumbers;
      if (optional && j.is_array() && j.empty()) break;  // none
      if (!j.is_array() || j.size() != std::size_t(p.count))
        throw ParameterError(name, "expected an array of " + std::to_string(p.count) + " numbers" +
                                       (optional ? " or []" : "") + ", got " + shown(j));
      for (std::size_t i = 0; i < j.size(); ++i) {
        if (!j[i].is_number()) throw ParameterError(name, "value " + std::to_string(i + 1) + " is not a number");
        v.numbers.push_back(checked(p, j[i].get<double>(), p.integer, "value " + std::to_string(i + 1) + " "));
      }
      break;
    }
    case T::NumberList:
      if (!j.is_array() || j.empty() || j.size() > std::size_t(p.count))
        throw ParameterError(name, "expected an array of 1 to " + std::to_string(p.count) + " numbers, got " + shown(j));
      for (std::size_t i = 0; i < j.size(); ++i) {
        if (!j[i].is_number()) throw ParameterError(name, "value " + std::to_string(i + 1) + " is not a number");
        v.numbers.push_back(checked(p, j[i].get<double>(), p.integer, "value " + std::to_string(i + 1) + " "));
      }
      break;
    case T::NumberLists:
      if (!j.is_array()) throw wrongType();
      if (j.size() > std::size_t(p.maxLists))
        throw ParameterError(name, "at most " + std::to_string(p.maxLists) + " lists of " + std::to_string(p.count) +
                                         " numbers, got " + std::to_string(j.size()));
      for (std::size_t l = 0; l < j.size(); ++l) {
        const std::string which = "list " + std::to_string(l + 1) + " ";
        if (!j[l].is_array() || j[l].size() != std::size_t(p.count))
          throw ParameterError(name, which + "must be an array of " + std::to_string(p.count) + " numbers, got " +
                                         shown(j[l]));
        for (std::size_t i = 0; i < j[l].size(); ++i) {
          const std::string what = which + "value " + std::to_string(i + 1) + " ";
          if (!j[l][i].is_number()) throw ParameterError(name, what + "is not a number");
          v.numbers.push_back(checked(p, j[l][i].get<double>(), p.integer, what));
        }
      }
      break;
    case T::TransferFunction:
      if (j.is_string()) {
        v.text = j.get<std::string>();
        if (!isPreset(p, v.text))
          throw ParameterError(name, "unknown preset " + shown(j) + " (known: " + presetsText(p) + ")");
      } else if (j.is_object()) {
        v.text = j.dump();
        v.json = true;
        v.source = name;
      } else {
        throw wrongType();
      }
      break;
    case T::Text:
      if (!j.is_string()) throw wrongType();
      v.text = j.get<std::string>();
      break;
  }
  return v;
}

std::string readFile(const std::string& name, const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ParameterError(name, "cannot open the transfer function file " + inQuotes(file.string()));
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

double parseNumber(const ParameterDescription& p, std::string_view text, bool integer, const std::string& what) {
  const std::string s(text);
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || std::isspace(static_cast<unsigned char>(s[0])))
    throw ParameterError(std::string(p.name), what + "expected a number, got " + inQuotes(text));
  return checked(p, v, integer, what);
}

// `count` numbers separated by the parameter's separator, appended to `out`; `which` names the
// list in messages ("" or "list 2").
void parseNumberList(const ParameterDescription& p, std::string_view text, const std::string& which,
                     std::vector<double>& out) {
  const std::string name(p.name);
  std::string_view rest = text;
  for (int i = 0; i < p.count; ++i) {
    const std::size_t sep = rest.find(p.separator);
    if ((sep == std::string_view::npos) != (i + 1 == p.count) || rest.substr(0, sep).empty())
      throw ParameterError(name, (which.empty() ? "" : which + ": ") + "expected " + std::to_string(p.count) +
                                     " numbers separated by '" + std::string(1, p.separator) + "', got " +
                                     inQuotes(text));
    out.push_back(parseNumber(p, rest.substr(0, sep), p.integer,
                              (which.empty() ? "" : which + " ") + "value " + std::to_string(i + 1) + " "));
    if (sep != std::string_view::npos) rest.remove_prefix(sep + 1);
  }
}

ParameterValue fromTextValue(const ParameterDescription& p, std::string_view text) {
  const std::string name(p.name);
  ParameterValue v;
  switch (p.type) {
    case T::Flag:
      if (text == "on" || text == "true") v.flag = true;
      else if (text == "off" || text == "false") v.flag = false;
      else throw ParameterError(name, "expected on or off, got " + inQuotes(text));
      break;
    case T::Number:
    case T::Integer: v.numbers = {parseNumber(p, text, p.type == T::Integer, "")}; break;
    case T::NumberOrAuto: v.numbers = {text == "auto" ? NAN : parseNumber(p, text, false, "")}; break;
    case T::Choice:
      if (!isChoice(p, text)) throw ParameterError(name, "expected one of " + choicesText(p) + ", got " + inQuotes(text));
      v.text = text;
      break;
    case T::Numbers: parseNumberList(p, text, "", v.numbers); break;
    case T::OptionalNumbers:
      if (text != "none") parseNumberList(p, text, "", v.numbers);
      break;
    case T::NumberList: {
      std::string_view rest = text;
      for (int i = 0;; ++i) {
        const std::size_t sep = rest.find(p.separator);
        if (i == p.count || rest.substr(0, sep).empty())
          throw ParameterError(name, "expected 1 to " + std::to_string(p.count) + " numbers separated by '" +
                                         std::string(1, p.separator) + "', got " + inQuotes(text));
        v.numbers.push_back(parseNumber(p, rest.substr(0, sep), p.integer, "value " + std::to_string(i + 1) + " "));
        if (sep == std::string_view::npos) break;
        rest.remove_prefix(sep + 1);
      }
      break;
    }
    case T::NumberLists: {
      if (text == "none") break;
      std::string_view rest = text;
      for (int l = 0;; ++l) {
        if (l == p.maxLists)
          throw ParameterError(name, "at most " + std::to_string(p.maxLists) + " lists of " + std::to_string(p.count) +
                                         " numbers, got more in " + inQuotes(text));
        const std::size_t end = rest.find(';');
        parseNumberList(p, rest.substr(0, end), p.maxLists > 1 ? "list " + std::to_string(l + 1) : "", v.numbers);
        if (end == std::string_view::npos) break;
        rest.remove_prefix(end + 1);
      }
      break;
    }
    case T::TransferFunction:
      v.text = text;
      if (isPreset(p, text)) break;
      // Not a preset: a file. Only names that look like one are read, so a mistyped preset is
      // reported as such rather than as a missing file.
      if (std::filesystem::path(text).extension() != ".json" && !std::filesystem::exists(text))
        throw ParameterError(name, "unknown preset " + inQuotes(text) + " (known: " + presetsText(p) +
                                       "), and no such .json file");
      v.text = readFile(name, text);
      v.json = true;
      v.source = std::string(text);
      break;
    case T::Text: v.text = text; break;
  }
  return v;
}

}  // namespace

const char* toString(ParameterRequest request) {
  switch (request) {
    case ParameterRequest::Camera: return "set_camera";
    case ParameterRequest::Params: return "set_params";
    case ParameterRequest::TransferFunction: return "set_transfer_function";
    case ParameterRequest::Input: return "command line";
  }
  return "?";
}

std::string modeNames(ModeMask modes) {
  if ((modes & kAllModes) == kAllModes) return "all modes";
  std::string out;
  for (BlendMode m : {BlendMode::Composite, BlendMode::Mip, BlendMode::MinIp, BlendMode::Average, BlendMode::Xray,
                      BlendMode::Iso})
    if (modes & modeBit(m)) out += (out.empty() ? "" : ", ") + std::string(toString(m));
  return out;
}

std::span<const ParameterDescription> parameterDescriptions() { return kParameters; }

const ParameterDescription* findParameter(std::string_view name) {
  for (const ParameterDescription& p : kParameters)
    if (p.name == name) return &p;
  return nullptr;
}

std::span<const ParameterDescription> inputParameterDescriptions() { return kInputParameters; }

const ParameterDescription* findInputParameter(std::string_view name) {
  for (const ParameterDescription& p : kInputParameters)
    if (p.name == name) return &p;
  return nullptr;
}

ParameterError::ParameterError(std::string parameter, std::string detail)
    : std::invalid_argument(parameter + ": " + detail), m_parameter(std::move(parameter)), m_detail(std::move(detail)) {}

void checkJsonNesting(std::string_view json, int maxDepth) {
  int depth = 0;
  bool inString = false;
  for (std::size_t i = 0; i < json.size(); ++i) {
    const char c = json[i];
    if (inString) {
      if (c == '\\') ++i;  // an escaped character, whatever it is, cannot end the string
      else if (c == '"') inString = false;
      continue;
    }
    if (c == '"') inString = true;
    else if (c == '[' || c == '{') {
      if (++depth > maxDepth)
        throw ParameterError("json", "nested deeper than " + std::to_string(maxDepth) + " arrays or objects");
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

}  // namespace tilecast

namespace tilecast {

ParameterSet ParameterSet::fromJson(std::string_view text, ParameterRequest request) {
  checkJsonNesting(text);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw ParameterError("request", "not valid JSON (" + jsonParseReason(e.what()) + ")");
  }
  if (!j.is_object()) throw ParameterError("request", "expected a JSON object");
  ParameterSet out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() == "type" || it.key() == "id") continue;
    const ParameterDescription* p = findParameter(it.key());
    if (!p || p->request != request) {
      std::string known;
      for (const ParameterDescription& d : kParameters)
        if (d.request == request) known += (known.empty() ? "" : ", ") + std::string(d.name);
      throw ParameterError(it.key(), std::string("not a field of ") + toString(request) + " (its fields: " + known +
                                         (p ? "; this one belongs to " + std::string(toString(p->request)) : "") + ")");
    }
    out.m_values[it.key()] = fromJsonValue(*p, it.value());
  }
  return out;
}

void ParameterSet::setText(std::string_view name, std::string_view text) {
  const ParameterDescription* p = findParameter(name);
  if (!p) p = findInputParameter(name);
  if (!p) throw ParameterError(std::string(name), "not a parameter");
  m_values[std::string(name)] = fromTextValue(*p, text);
}

const ParameterValue& ParameterSet::get(std::string_view name) const { return m_values.find(name)->second; }

std::vector<std::string> ParameterSet::names() const {
  std::vector<std::string> out;
  for (const auto& [name, value] : m_values) out.push_back(name);
  return out;
}

}  // namespace tilecast
