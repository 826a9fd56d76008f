#include "cli_common.hpp"

#include <cstdio>
#include <sstream>
#include <vector>

#include <unistd.h>

#include "cli_parameters.hpp"
#include "tilecast/dvh.hpp"
#include "tilecast/frame_of_reference.hpp"
#include "tilecast/rasterize.hpp"
#include "tilecast/rt_struct.hpp"

namespace tilecast::cli {

namespace {

std::vector<double> parseNumbers(const std::string& text, char separator, const std::string& option,
                                 std::size_t count, const char* expected) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, separator)) {
    char* end = nullptr;
    double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(v))
      throw UsageError(option + ": expected " + expected + ", got '" + text + "'");
    out.push_back(v);
  }
  if (out.size() != count) throw UsageError(option + ": expected " + expected + ", got '" + text + "'");
  return out;
}

}  // namespace

ImageSize parseWindowSize(const std::string& text, const std::string& option) {
  auto v = parseNumbers(text, 'x', option, 2, "WIDTHxHEIGHT, e.g. 1400x900");
  if (v[0] < 1 || v[1] < 1 || v[0] > 16384 || v[1] > 16384 || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]))
    throw UsageError(option + ": width and height must be integers in 1..16384, got '" + text + "'");
  return {int(v[0]), int(v[1])};
}

// The names of rawType's choices in the one parameter description, and only those.
VoxelType parseVoxelType(const std::string& text, const std::string& option) {
  if (text == "u8") return VoxelType::U8;
  if (text == "i16") return VoxelType::I16;
  if (text == "u16") return VoxelType::U16;
  if (text == "f32") return VoxelType::F32;
  throw UsageError(option + ": expected one of u8, i16, u16, f32, got '" + text + "'");
}

void printJson(const nlohmann::ordered_json& j) {
  // Invalid UTF-8 in a file name is replaced rather than thrown on: the line is for reading.
  std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace).c_str());
  std::fflush(stdout);
}

void InputOptions::addTo(CLI::App& app) {
  app.add_option("INPUT", input,
                 "Volume file (.nrrd .nhdr .mhd .mha .tif .nii .nii.gz, a DICOM file such as an RTDOSE, a folder "
                 "of image slices or of DICOM files, a raw file with --raw-*) or a phantom: phantom:NAME[:SIZE]")
      ->required();
  // The options, their names and help, are those of the one parameter description.
  auto add = [](CLI::App& to, const char* name, auto& value) {
    const InputOption o = inputOption(name);
    return to.add_option(o.flag, value, o.help);
  };
  add(app, "series", seriesUid);
  auto* group = app.add_option_group("Raw input", "Describe a headerless raw file");
  add(*group, "rawDims", rawDims);
  add(*group, "rawType", rawType);
  add(*group, "rawSpacing", rawSpacing);
  add(*group, "rawEndian", rawEndian)->check(CLI::IsMember({"little", "big"}));
  add(*group, "rawOffset", rawOffset);
}

Volume InputOptions::open(const LoadOptions& loadOptions) const {
  LoadOptions load = loadOptions;
  load.seriesUid = seriesUid;
  if (rawDims.empty()) {
    if (!rawType.empty()) throw UsageError("--raw-type needs --raw-dims");
    return openVolume(input, load);
  }
  ParameterSet given;  // typed and ranged by the one description
  try {
    given.setText("rawDims", rawDims);
    given.setText("rawSpacing", rawSpacing);
    if (!rawType.empty()) given.setText("rawType", rawType);
  } catch (const std::exception& e) {
    throwAsUsageError(e);
  }
  RawOptions raw;
  const std::vector<double>& dims = given.get("rawDims").numbers;
  const std::vector<double>& spacing = given.get("rawSpacing").numbers;
  raw.dims = {std::int64_t(dims[0]), std::int64_t(dims[1]), std::int64_t(dims[2])};
  if (rawType.empty()) throw UsageError("--raw-dims needs --raw-type (u8, i16, u16, f32)");
  raw.type = parseVoxelType(rawType, "--raw-type");
  raw.spacingMm = {spacing[0], spacing[1], spacing[2]};
  raw.bigEndian = rawEndian == "big";
  raw.headerBytes = rawOffset;
  return loadRaw(input, raw, load);
}

Volume InputOptions::load(bool quiet) const {
  Progress progress("loading " + input, quiet);
  LoadOptions options;
  options.progress = progress.callback();
  return open(options);
}

std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) out.push_back(item);
  return out;
}

Volume loadQuiet(const std::string& spec, bool quiet) {
  Progress progress("loading " + spec, quiet);
  LoadOptions options;
  options.progress = progress.callback();
  return openVolume(spec, options);
}

bool isRtStruct(const std::string& path) {
  if (!isDicomFile(path)) return false;
  try {
    loadRtStruct(path);
    return true;
  } catch (const VolumeError&) {
    return false;
  }
}

void DoseInputOptions::addTo(CLI::App& app) {
  for (auto [name, value] : {std::pair{"dose", &dose}, std::pair{"structures", &structures}, std::pair{"names", &names}}) {
    const InputOption o = inputOption(name);
    app.add_option(o.flag, *value, o.help);
  }
  for (auto [name, value] : {std::pair{"labels", &labels}, std::pair{"allowFrameMismatch", &allowFrameMismatch}}) {
    const InputOption o = inputOption(name);
    app.add_flag(o.flag, *value, o.help);
  }
}

void DoseInputOptions::addStructures(Scene& scene, bool quiet) const {
  if (structures.empty()) {
    if (!names.empty()) throw UsageError("--names: needs --structures");
    if (labels) throw UsageError("--labels: needs --structures");
    return;
  }
  const Volume& primary = *scene.primary().volume;
  const std::vector<std::string> wanted = names.empty() ? std::vector<std::string>{} : splitList(names);
  StructureMasks masks;
  Volume mask;
  std::string frame;
  try {
    if (isRtStruct(structures)) {
      if (labels) throw UsageError("--labels: does not apply to an RTSTRUCT");
      const StructureSet set = loadRtStruct(structures);
      frame = set.frameOfReferenceUid;
      std::vector<std::size_t> indices = findRois(set, wanted);
      mask = rasterizeStructures(set, primary.grid(), indices);
      if (indices.empty())
        for (std::size_t i = 0; i < set.rois.size(); ++i) indices.push_back(i);
      for (std::size_t i : indices) masks.names.push_back(set.rois[i].name);
    } else {
      mask = loadQuiet(structures, quiet);
      frame = mask.metadata.frameOfReferenceUid;
      masks.encoding = labels ? StructureEncoding::Labels : StructureEncoding::Bitmask;
      masks.names = wanted;
    }
  } catch (const UsageError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--structures: ") + e.what());
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("--structures: ") + e.what());
  }
  try {
    const std::vector<std::string> warnings = checkSameFrameOfReference(
        std::vector<FrameOfReferenceItem>{{"image", primary.metadata.frameOfReferenceUid}, {"structures", frame}},
        allowFrameMismatch);
    if (primary.grid().hasPatientSpace && mask.grid().hasPatientSpace)
      checkGridsOverlap(mask.grid(), primary.grid(), "structures", "image");
    else if (primary.grid().hasPatientSpace != mask.grid().hasPatientSpace)
      throw GeometryMismatchError(std::string("the ") + (mask.grid().hasPatientSpace ? "image" : "structure volume") +
                                  " has no patient space, so the structures cannot be placed on it");
    if (!quiet && (!primary.metadata.frameOfReferenceUid.empty() || !frame.empty()))
      for (const std::string& w : warnings) std::fprintf(stderr, "tilecast: --structures: %s\n", w.c_str());
  } catch (const GeometryMismatchError& e) {
    throw UsageError(std::string("--structures: ") + e.what());
  }
  std::vector<Field> fields;
  try {
    fields = structureFields(mask, masks);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--structures: ") + e.what());
  }
  if (fields.empty()) throw UsageError("--structures: " + structures + " holds no structure voxel");
  if (scene.size() + int(fields.size()) > kMaxSceneFields)
    throw UsageError("--structures: " + std::to_string(fields.size()) + " structures; a scene holds at most " +
                     std::to_string(kMaxSceneFields - scene.size()) + " more fields");
  for (Field& f : fields) {
    if (scene.find(f.name)) f.name = "structure " + f.name;  // "dose" or the image's own name
    scene.add(std::move(f));
  }
}


void DoseInputOptions::addDose(Scene& scene, bool quiet) const {
  if (dose.empty()) {
    if (allowFrameMismatch && structures.empty()) throw UsageError("--allow-frame-mismatch: needs --dose or --structures");
    addStructures(scene, quiet);
    return;
  }
  Progress progress("loading " + dose, quiet);
  LoadOptions options;
  options.progress = progress.callback();
  Volume v;
  try {
    v = openVolume(dose, options);
  } catch (const std::exception& e) {
    // Like INPUT's: a file that cannot be read is not a usage error (exit code 1).
    throw std::runtime_error(std::string("--dose: ") + e.what());
  }
  const Volume& primary = *scene.primary().volume;
  try {
    const std::vector<std::string> warnings = checkSameFrameOfReference(
        std::vector<FrameOfReferenceItem>{{"image", primary.metadata.frameOfReferenceUid},
                                          {"dose", v.metadata.frameOfReferenceUid}},
        allowFrameMismatch);
    if (primary.grid().hasPatientSpace && v.grid().hasPatientSpace)
      checkGridsOverlap(v.grid(), primary.grid(), "dose", "image");
    else if (primary.grid().hasPatientSpace != v.grid().hasPatientSpace)
      throw GeometryMismatchError(std::string("the ") + (v.grid().hasPatientSpace ? "image" : "dose") +
                                  " has no patient space (its file gives no position and orientation), so "
                                  "the dose cannot be placed on it");
    if (!quiet && (!primary.metadata.frameOfReferenceUid.empty() || !v.metadata.frameOfReferenceUid.empty()))
      for (const std::string& w : warnings) std::fprintf(stderr, "tilecast: --dose: %s\n", w.c_str());
  } catch (const GeometryMismatchError& e) {
    throw UsageError(std::string("--dose: ") + e.what());
  }
  if (!quiet && !v.metadata.units.empty() && v.metadata.units != "GY" && v.metadata.units != "Gy")
    std::fprintf(stderr, "tilecast: --dose: %s holds %s, not Gy; the prescription is read in those units\n",
                 dose.c_str(), v.metadata.units.c_str());
  scene.add({"dose", FieldKind::Dose, std::make_shared<const Volume>(std::move(v)), {}});
  addStructures(scene, quiet);
}

Progress::Progress(std::string label, bool quiet)
    : m_label(std::move(label)), m_enabled(!quiet && isatty(fileno(stderr))), m_start(std::chrono::steady_clock::now()) {}

Progress::~Progress() {
  if (m_shown) std::fprintf(stderr, "\r%s 100%%   \n", m_label.c_str());
}

void Progress::update(double fraction) {
  if (!m_enabled) return;
  // Short jobs stay silent: only show once the work has taken a second.
  if (!m_shown && std::chrono::steady_clock::now() - m_start < std::chrono::seconds(1)) return;
  int percent = int(std::clamp(fraction, 0.0, 1.0) * 100);
  if (percent == m_lastPercent) return;
  m_lastPercent = percent;
  m_shown = true;
  int bars = percent / 5;
  std::fprintf(stderr, "\r%s [%.*s%*s] %3d%%", m_label.c_str(), bars, "####################", 20 - bars, "", percent);
  std::fflush(stderr);
}

}  // namespace tilecast::cli
