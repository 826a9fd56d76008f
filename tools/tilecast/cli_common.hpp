// Pieces shared by the `tilecast` sub-commands: input options, value parsing, progress display.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "tilecast/tilecast.hpp"

namespace tilecast::cli {

// A usage error found after CLI11's own parsing (reported like one, exit code 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// INPUT plus the flags that describe a raw file.
struct InputOptions {
  std::string input;
  std::string rawDims, rawType, rawSpacing = "1,1,1", rawEndian = "little";
  std::uint64_t rawOffset = 0;
  std::string seriesUid;  // --series: which series of a DICOM folder

  void addTo(CLI::App& app);
  Volume open(const LoadOptions& load) const;
  // open(), with progress on the terminal unless quiet.
  Volume load(bool quiet) const;
};

// --dose FILE: a dose volume (RTDOSE, NRRD, NIfTI, ...) drawn over INPUT, on its own grid.
struct DoseInputOptions {
  std::string dose, structures, names;
  bool labels = false;
  bool allowFrameMismatch = false;

  void addTo(CLI::App& app);
  bool given() const { return !dose.empty(); }
  // Loads the dose and adds it to `scene` as the field "dose", after checking that it belongs
  // with the scene's primary field: the same frame of reference (unless allowFrameMismatch) and,
  // in patient space, overlapping grids. Then the structures, one field each (structureFields()),
  // checked the same way; an RTSTRUCT is rasterised on the primary field's grid. Prints what it
  // noticed unless quiet. Throws UsageError naming --dose or --structures for a volume that does
  // not fit, std::runtime_error for one that cannot be read.
  void addDose(Scene& scene, bool quiet) const;

 private:
  void addStructures(Scene& scene, bool quiet) const;
};

// "a,b,c" → {"a", "b", "c"}.
std::vector<std::string> splitList(const std::string& text);
// openVolume() with a progress line on a terminal (unless quiet).
Volume loadQuiet(const std::string& spec, bool quiet);
// Whether the file is a DICOM RTSTRUCT.
bool isRtStruct(const std::string& path);

// Progress on stderr for work that outlasts a second or two, and only on a terminal.
class Progress {
 public:
  Progress(std::string label, bool quiet);
  ~Progress();
  void update(double fraction);
  std::function<void(double)> callback() {
    return [this](double f) { update(f); };
  }

 private:
  std::string m_label;
  bool m_enabled;
  bool m_shown = false;
  int m_lastPercent = -1;
  std::chrono::steady_clock::time_point m_start;
};

// A window's size (not a frame's: that is the `size` parameter, tilecast/parameters.hpp).
ImageSize parseWindowSize(const std::string& text, const std::string& option);
VoxelType parseVoxelType(const std::string& text, const std::string& option);
// One line of JSON on stdout (statistics, endpoints): what scripts read.
void printJson(const nlohmann::ordered_json& j);

void addRenderCommand(CLI::App& app);
void addInfoCommand(CLI::App& app);
void addDvhCommand(CLI::App& app);
void addVolumeCommands(CLI::App& app);  // phantom, convert
void addParamsCommand(CLI::App& app);

}  // namespace tilecast::cli
