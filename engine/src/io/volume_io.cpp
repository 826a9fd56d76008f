// The error type of the loaders and the dispatch from a path to the right reader.
#include "tilecast/volume_io.hpp"

#include <algorithm>
#include <cstdlib>
#include <string_view>

#include "io/io_util.hpp"
#include "tilecast/phantom.hpp"

namespace tilecast {

namespace {

std::string composeMessage(const std::filesystem::path& file, const std::string& field,
                           const std::string& message) {
  std::string out = file.empty() ? std::string() : file.string() + ": ";
  if (!field.empty()) out += "field '" + field + "': ";
  return out + message;
}

bool isDigit(char c) { return c >= '0' && c <= '9'; }

// "slice2.png" before "slice10.png": runs of digits compare by value, the rest by character.
bool naturalLess(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (isDigit(a[i]) && isDigit(b[j])) {
      std::size_t i0 = i, j0 = j;
      while (i0 < a.size() && a[i0] == '0') ++i0;
      while (j0 < b.size() && b[j0] == '0') ++j0;
      std::size_t i1 = i0, j1 = j0;
      while (i1 < a.size() && isDigit(a[i1])) ++i1;
      while (j1 < b.size() && isDigit(b[j1])) ++j1;
      std::string_view da(a.data() + i0, i1 - i0), db(b.data() + j0, j1 - j0);
      if (da.size() != db.size()) return da.size() < db.size();
      if (da != db) return da < db;
      // Equal values: fewer leading zeros first, so the order is still total.
      if (i1 - i != j1 - j) return i1 - i < j1 - j;
      i = i1;
      j = j1;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

bool isSliceImage(const std::filesystem::path& p) {
  static const char* kExtensions[] = {".png", ".tif", ".tiff", ".pgm", ".jpg", ".jpeg", ".exr"};
  std::string ext = io::toLower(p.extension().string());
  return std::any_of(std::begin(kExtensions), std::end(kExtensions), [&](const char* e) { return ext == e; });
}

bool holdsDicom(const std::filesystem::path& dir) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    std::error_code typeError;
    if (entry.is_regular_file(typeError) && isDicomFile(entry.path())) return true;
  }
  return false;
}

Volume loadDirectory(const std::filesystem::path& dir, const LoadOptions& options) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    std::error_code typeError;
    if (entry.is_regular_file(typeError) && isSliceImage(entry.path())) files.push_back(entry.path());
  }
  if (ec) throw VolumeError(dir, "", "cannot list the directory: " + ec.message());
  if (files.empty() && holdsDicom(dir)) return loadDicomSeries(dir, options);
  if (files.empty())
    throw VolumeError(dir, "",
                      "the directory holds no image slices (.png, .tif, .tiff, .pgm, .jpg, .exr) and no DICOM files");
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) {
    return naturalLess(a.filename().string(), b.filename().string());
  });
  Volume volume = loadImageStack(files, options);
  volume.name = dir.string();
  return volume;
}

}  // namespace

VolumeError::VolumeError(const std::filesystem::path& file, const std::string& field,
                         const std::string& message)
    : std::runtime_error(composeMessage(file, field, message)), m_file(file), m_field(field) {}

Volume loadVolume(const std::filesystem::path& path, const LoadOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return loadDirectory(path, options);
  if (!std::filesystem::exists(path, ec)) throw VolumeError(path, "", "no such file or directory");
  std::string ext = io::toLower(path.extension().string());
  if (ext == ".nrrd" || ext == ".nhdr") return loadNrrd(path, options);
  if (ext == ".mhd" || ext == ".mha") return loadMetaImage(path, options);
  std::string name = io::toLower(path.filename().string());
  if (ext == ".nii" || (name.size() > 7 && name.ends_with(".nii.gz"))) return loadNifti(path, options);
  if (ext == ".dcm" || ext == ".dicom" || isDicomFile(path)) return loadDicomFile(path, options);
  if (ext == ".tif" || ext == ".tiff") {
    Volume volume = loadImageStack({path}, options);
    volume.name = path.string();
    return volume;
  }
  throw VolumeError(path, "",
                    "unknown volume format '" + ext +
                        "'; known: .nrrd/.nhdr (NRRD), .mhd/.mha (MetaImage), .tif/.tiff (multi-page), "
                        ".nii/.nii.gz (NIfTI), DICOM files (.dcm, RTDOSE or one slice), or a directory of image "
                        "slices or DICOM files; raw files need explicit raw options (dims, type, "
                        "spacing, endianness)");
}

Volume openVolume(const std::string& spec, const LoadOptions& options) {
  constexpr std::string_view kPrefix = "phantom:";
  if (!spec.starts_with(kPrefix)) return loadVolume(spec, options);
  std::string rest = spec.substr(kPrefix.size());
  int n = 128;
  if (auto colon = rest.find(':'); colon != std::string::npos) {
    std::string size = rest.substr(colon + 1);
    rest.resize(colon);
    char* end = nullptr;
    long parsed = std::strtol(size.c_str(), &end, 10);
    if (size.empty() || *end != '\0' || parsed < 1 || parsed > 1024)
      throw std::invalid_argument("phantom size '" + size + "' in '" + spec + "': expected an integer in 1..1024");
    n = int(parsed);
  }
  return makePhantom(rest, n);
}

}  // namespace tilecast
