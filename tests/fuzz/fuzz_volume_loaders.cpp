// libFuzzer target: every volume loader's header parser. The first byte chooses the format (NRRD,
// MetaImage, NIfTI, DICOM, TIFF, a folder of one PNG slice, detached MetaImage and NRRD headers);
// the rest is written to a file of that kind in a private folder and loaded with a 16 MiB limit. Bad input must be a VolumeError (or another
// std::exception a loader documents); a crash, abort, leak or undefined behaviour is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "tilecast/volume_io.hpp"

using namespace tilecast;
namespace fs = std::filesystem;

namespace {

const fs::path& folder() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("tilecast-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const char* const kNames[] = {"v.nrrd", "v.mha", "v.nii", "v.dcm", "v.tif", "stack/a.png", "v.mhd", "v.nhdr"};
  const fs::path file = folder() / kNames[data[0] % 8];
  fs::create_directories(file.parent_path());
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), std::streamsize(size - 1));
  }
  LoadOptions options;
  options.maxBytes = 16u << 20;
  try {
    (void)loadVolume(file.parent_path().filename() == "stack" ? file.parent_path() : file, options);
  } catch (const std::exception&) {
  }
  return 0;
}
