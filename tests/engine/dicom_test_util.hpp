// Writing small DICOM files for the loader tests with GDCM: image slices and RTDOSE objects whose
// every attribute the test controls (including leaving one out), and re-encoding them with GDCM's
// codecs.
#pragma once

#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageReader.h>
#include <gdcmImageWriter.h>
#include <gdcmWriter.h>

#include <atomic>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "tilecast/geometry.hpp"

namespace dicomtest {

namespace fs = std::filesystem;

// A fresh directory under the system temp folder, removed with everything in it.
struct TempDir {
  fs::path path;
  TempDir() {
    static std::atomic<int> counter{0};
    std::random_device rd;
    path = fs::temp_directory_path() / ("tilecast_dicom_" + std::to_string(rd()) + "_" + std::to_string(counter++));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path operator/(const std::string& name) const { return path / name; }
};

inline std::string ds(tilecast::Vec3 v) {
  return std::to_string(v.x) + "\\" + std::to_string(v.y) + "\\" + std::to_string(v.z);
}

struct Object {
  gdcm::DataSet set;
  std::set<std::pair<std::uint16_t, std::uint16_t>> omit;  // tags to leave out

  void text(std::uint16_t g, std::uint16_t e, gdcm::VR vr, std::string value) {
    if (omit.count({g, e})) return;
    if (value.size() % 2) value += vr == gdcm::VR::UI ? '\0' : ' ';
    gdcm::DataElement de(gdcm::Tag(g, e));
    de.SetVR(vr);
    de.SetByteValue(value.data(), gdcm::VL(std::uint32_t(value.size())));
    set.Replace(de);
  }
  void us(std::uint16_t g, std::uint16_t e, std::uint16_t value) {
    if (omit.count({g, e})) return;
    gdcm::DataElement de(gdcm::Tag(g, e));
    de.SetVR(gdcm::VR::US);
    de.SetByteValue(reinterpret_cast<const char*>(&value), 2);
    set.Replace(de);
  }
  void pixels(const void* data, std::size_t bytes) {
    gdcm::DataElement de(gdcm::Tag(0x7FE0, 0x0010));
    de.SetVR(gdcm::VR::OW);
    de.SetByteValue(static_cast<const char*>(data), gdcm::VL(std::uint32_t(bytes)));
    set.Replace(de);
  }
  void write(const fs::path& file,
             gdcm::TransferSyntax::TSType ts = gdcm::TransferSyntax::ExplicitVRLittleEndian) const {
    gdcm::Writer w;
    w.GetFile().SetDataSet(set);
    w.GetFile().GetHeader().SetDataSetTransferSyntax(ts);
    w.SetFileName(file.string().c_str());
    if (!w.Write()) throw std::runtime_error("cannot write " + file.string());
  }
};

// One CT or MR slice of int16 (or uint16) pixels.
struct Slice {
  int rows = 4, columns = 3;
  tilecast::Vec3 positionMm{0, 0, 0};
  tilecast::Vec3 rowDirection{1, 0, 0}, columnDirection{0, 1, 0};
  double rowSpacingMm = 0.5, columnSpacingMm = 0.75;
  std::string modality = "CT", seriesUid = "1.2.3.4", frameOfReferenceUid = "1.2.3.9";
  std::string description = "test series";
  std::optional<double> slope = 1, intercept = -1024;
  std::optional<double> sliceThicknessMm;
  bool isSigned = false;
  std::vector<std::uint16_t> values;  // rows × columns; filled with `fill` when empty
  std::uint16_t fill = 0;
  std::set<std::pair<std::uint16_t, std::uint16_t>> omit;
  int instance = 1;

  Object object() const {
    Object o;
    o.omit = omit;
    std::string sop = "1.2.3.5." + std::to_string(instance) + "." + std::to_string(std::random_device{}() % 100000);
    o.text(0x0008, 0x0016, gdcm::VR::UI, "1.2.840.10008.5.1.4.1.1.2");
    o.text(0x0008, 0x0018, gdcm::VR::UI, sop);
    o.text(0x0008, 0x0060, gdcm::VR::CS, modality);
    o.text(0x0008, 0x103E, gdcm::VR::LO, description);
    if (sliceThicknessMm) o.text(0x0018, 0x0050, gdcm::VR::DS, std::to_string(*sliceThicknessMm));
    o.text(0x0020, 0x000D, gdcm::VR::UI, "1.2.3.3");
    o.text(0x0020, 0x000E, gdcm::VR::UI, seriesUid);
    o.text(0x0020, 0x0013, gdcm::VR::IS, std::to_string(instance));
    o.text(0x0020, 0x0032, gdcm::VR::DS, ds(positionMm));
    o.text(0x0020, 0x0037, gdcm::VR::DS, ds(rowDirection) + "\\" + ds(columnDirection));
    o.text(0x0020, 0x0052, gdcm::VR::UI, frameOfReferenceUid);
    o.us(0x0028, 0x0002, 1);
    o.text(0x0028, 0x0004, gdcm::VR::CS, "MONOCHROME2");
    o.us(0x0028, 0x0010, std::uint16_t(rows));
    o.us(0x0028, 0x0011, std::uint16_t(columns));
    o.text(0x0028, 0x0030, gdcm::VR::DS, std::to_string(rowSpacingMm) + "\\" + std::to_string(columnSpacingMm));
    o.us(0x0028, 0x0100, 16);
    o.us(0x0028, 0x0101, 16);
    o.us(0x0028, 0x0102, 15);
    o.us(0x0028, 0x0103, isSigned ? 1 : 0);
    if (intercept) o.text(0x0028, 0x1052, gdcm::VR::DS, std::to_string(*intercept));
    if (slope) o.text(0x0028, 0x1053, gdcm::VR::DS, std::to_string(*slope));
    std::vector<std::uint16_t> v = values;
    if (v.empty()) v.assign(std::size_t(rows * columns), fill);
    if (!omit.count({0x7FE0, 0x0010})) o.pixels(v.data(), v.size() * 2);
    return o;
  }
  void write(const fs::path& file,
             gdcm::TransferSyntax::TSType ts = gdcm::TransferSyntax::ExplicitVRLittleEndian) const {
    object().write(file, ts);
  }
};

// Re-encodes a DICOM image file with one of GDCM's codecs.
inline void recode(const fs::path& in, const fs::path& out, gdcm::TransferSyntax::TSType ts) {
  gdcm::ImageReader reader;
  reader.SetFileName(in.string().c_str());
  if (!reader.Read()) throw std::runtime_error("cannot read " + in.string());
  gdcm::ImageChangeTransferSyntax change;
  change.SetTransferSyntax(ts);
  change.SetInput(reader.GetImage());
  if (!change.Change()) throw std::runtime_error("cannot change the transfer syntax of " + in.string());
  gdcm::ImageWriter writer;
  writer.SetFile(reader.GetFile());
  writer.SetImage(change.GetOutput());
  writer.SetFileName(out.string().c_str());
  if (!writer.Write()) throw std::runtime_error("cannot write " + out.string());
}

// Cuts a file to its first `bytes`.
inline void truncateFile(const fs::path& file, std::uintmax_t bytes) { fs::resize_file(file, bytes); }

}  // namespace dicomtest
