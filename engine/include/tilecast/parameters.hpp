/// @file
/// One description of every frame parameter (its name, type, unit, range, default and the blend
/// modes that use it), and the parsing of parameters from a request's JSON object or from
/// command-line text.
///
/// `tilecast render` and `tilecast serve` make their options from parameterDescriptions(), the
/// render server validates set_camera, set_params and set_transfer_function with
/// ParameterSet::fromJson, docs/PROTOCOL.md's parameter table is `tilecast params --markdown`
/// (a test checks the two agree), and the Python client's table is checked against
/// `tilecast params --json`. So a parameter's name, range and meaning are written once, here.
/// frame_parameters.hpp applies parsed parameters to a frame's state.
#pragma once

#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "tilecast/render_settings.hpp"

namespace tilecast {

/// The largest image side, for the command line, the protocol and viewers alike: an 8192 × 8192
/// RGBA8 frame is 256 MiB, as much as a viewer should ever be made to hold.
inline constexpr int kMaxImageSide = 8192;
/// The deepest nesting of JSON arrays and objects accepted anywhere (control requests, transfer
/// functions): serialising and destroying a JSON value recurse once per level, so an unbounded
/// depth would be an unbounded stack.
inline constexpr int kMaxJsonDepth = 16;

/// What kind of value a parameter takes.
enum class ParameterType {
  Flag,              ///< JSON true/false; on the command line on|off (a bare option for `ortho`)
  Number,            ///< a finite number in [min, max]
  Integer,           ///< a whole number in [min, max]
  Choice,            ///< one of `choices`
  Numbers,           ///< `count` finite numbers, each in [min, max]; JSON an array, CLI "a,b,c"
  NumberOrAuto,      ///< a number in [min, max], or "auto"
  OptionalNumbers,   ///< like Numbers, or none: JSON [], command line "none"
  NumberList,        ///< 1 to `count` numbers, each in [min, max]: JSON an array, CLI "a,b,c"
  NumberLists,       ///< up to `maxLists` lists of `count` numbers each in [min, max]: JSON an
                     ///< array of arrays ([] for none); command line a repeated option "a,b,c"
                     ///< (the text of several is "a,b,c;d,e,f"), or "none"
  TransferFunction,  ///< a preset name or "auto"; JSON also an object in the transfer-function
                     ///< format, the command line also a .json file
  Text,              ///< any text: a file, a UID, a list of names (inputs of the command line)
};

/// The control request that carries a parameter.
enum class ParameterRequest {
  Camera,            ///< set_camera
  Params,            ///< set_params
  TransferFunction,  ///< set_transfer_function
  Input,             ///< none: what the command line loads (inputParameterDescriptions())
};
/// "set_camera", "set_params", "set_transfer_function", "command line" (Input).
const char* toString(ParameterRequest request);

/// A set of blend modes: bit i is BlendMode i.
using ModeMask = unsigned;
constexpr ModeMask modeBit(BlendMode mode) { return 1u << unsigned(mode); }
inline constexpr ModeMask kAllModes = 0x3f;
/// "composite, iso"; "all modes" for kAllModes.
std::string modeNames(ModeMask modes);

/// One parameter. Every field is a literal of the one table in parameters.cpp.
struct ParameterDescription {
  std::string_view name = {};    ///< the JSON key, camelCase
  std::string_view option = {};  ///< the command-line option without "--", kebab-case
  ParameterType type = ParameterType::Number;
  ParameterRequest request = ParameterRequest::Params;
  ModeMask modes = kAllModes;  ///< where it has a meaning; elsewhere giving it is an error
  double min = 0, max = 0;     ///< Number, Integer, Numbers, NumberOrAuto: each value's range
  int count = 1;               ///< Numbers, OptionalNumbers: how many; NumberLists: how many a list
  int maxLists = 0;            ///< NumberLists: the most lists
  bool integer = false;        ///< Numbers: whole numbers only
  char separator = ',';        ///< Numbers on the command line ("512x512" for the size)
  bool bare = false;           ///< Flag: a bare command-line option (--ortho), not --NAME on|off
  std::string_view unit = {};       ///< "mm", "deg", "dB", "1/mm", or empty
  std::string_view choices = {};    ///< Choice: "a|b|c"
  std::string_view defaultValue = {};  ///< as the command line spells it; "(...)" describes a computed one
  std::string_view help = {};
};

/// Every parameter, in the order the documentation lists them.
std::span<const ParameterDescription> parameterDescriptions();
/// The parameter of a JSON key, or nullptr.
const ParameterDescription* findParameter(std::string_view name);
/// What the command line loads a scene from beside INPUT (a DICOM series' UID, the dose and
/// structure files, the raw-file layout), described like the frame parameters but carried by no
/// request: a viewer asks for a frame of the scene the server loaded. `tilecast render`, `serve`,
/// `info` and `convert` make these options from it.
std::span<const ParameterDescription> inputParameterDescriptions();
/// The input parameter of a name, or nullptr.
const ParameterDescription* findInputParameter(std::string_view name);

/// A parameter that cannot be accepted: unknown, wrongly typed, out of range, conflicting with
/// another, or meaningless in the chosen mode. what() is "NAME: DETAIL" with the JSON key; the
/// command line reports "--OPTION: DETAIL" instead.
class ParameterError : public std::invalid_argument {
 public:
  ParameterError(std::string parameter, std::string detail);
  const std::string& parameter() const { return m_parameter; }
  const std::string& detail() const { return m_detail; }

 private:
  std::string m_parameter, m_detail;
};

/// A parsed, range-checked value. Which members are set depends on the parameter's type.
struct ParameterValue {
  bool flag = false;             ///< Flag
  std::vector<double> numbers;   ///< Number, Integer (one), Numbers (count); NumberOrAuto: NaN is auto;
                                 ///< OptionalNumbers: count or none; NumberLists: the lists one after another
  std::string text;              ///< Choice; TransferFunction: a preset name, or the JSON text
  bool json = false;             ///< TransferFunction: `text` is a function in JSON
  std::string source;            ///< TransferFunction JSON: where it came from, for messages
};

/// The parameters one request or one command line gave, by JSON key. A value type; every value
/// in it has passed its description's type and range checks (combinations are checked when
/// applied, see applyParameters).
class ParameterSet {
 public:
  /// The fields of a request's JSON object (at most kMaxJsonDepth deep). "type" and "id" belong
  /// to the protocol and are skipped; every other field must be a parameter that `request`
  /// carries. Throws ParameterError naming the field (or "request" when the text is not a JSON
  /// object).
  static ParameterSet fromJson(std::string_view json, ParameterRequest request);
  /// Parses command-line text for a parameter, a frame's or an input's. A TransferFunction's
  /// text that is not a preset name is read as a JSON file. Throws ParameterError naming the
  /// parameter.
  void setText(std::string_view name, std::string_view text);

  bool has(std::string_view name) const { return m_values.find(name) != m_values.end(); }
  /// Precondition: has(name).
  const ParameterValue& get(std::string_view name) const;
  std::vector<std::string> names() const;
  bool empty() const { return m_values.empty(); }

 private:
  std::map<std::string, ParameterValue, std::less<>> m_values;
};

/// Throws ParameterError("json", ...) if `json` nests arrays or objects deeper than `maxDepth`
/// (strings are skipped correctly; anything else about the text is left to the parser). Linear,
/// no recursion, no allocation.
void checkJsonNesting(std::string_view json, int maxDepth = kMaxJsonDepth);

}  // namespace tilecast
