/// @file
/// Reading and writing volumes: NRRD, MetaImage, raw, and image stacks (TIFF, PNG, ...).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "tilecast/volume.hpp"

namespace tilecast {

/// A load or save failed. what() names the file and, where one is at fault, the header field,
/// e.g. "head.nhdr: field 'sizes': expected 3 positive integers, got '256 -1 113'".
class VolumeError : public std::runtime_error {
 public:
  VolumeError(const std::filesystem::path& file, const std::string& field, const std::string& message);
  const std::filesystem::path& file() const { return m_file; }
  const std::string& field() const { return m_field; }

 private:
  std::filesystem::path m_file;
  std::string m_field;
};

/// Limits and progress reporting for every loader.
struct LoadOptions {
  /// Refuse any volume whose voxels would take more bytes than this (checked before allocating).
  std::uint64_t maxBytes = std::uint64_t{16} << 30;
  /// Called from the loading thread with the fraction done, 0..1. May be empty.
  std::function<void(double)> progress;
};

/// What a headerless raw file holds: loadRaw cannot know it from the file.
struct RawOptions {
  std::array<std::int64_t, 3> dims{0, 0, 0};
  VoxelType type = VoxelType::U8;
  Vec3 spacingMm{1, 1, 1};
  Vec3 originMm{0, 0, 0};
  bool bigEndian = false;
  std::uint64_t headerBytes = 0;  ///< bytes to skip at the start of the file
};

/// Picks the reader from the extension: .nrrd/.nhdr, .mhd/.mha, .tif/.tiff (multi-page),
/// or a directory (a stack of image slices sorted by file name). Throws VolumeError.
Volume loadVolume(const std::filesystem::path& path, const LoadOptions& options = {});

/// A file as loadVolume() reads it, or a built-in phantom named "phantom:NAME" or
/// "phantom:NAME:SIZE" (see phantom.hpp; default size 128).
Volume openVolume(const std::string& spec, const LoadOptions& options = {});

Volume loadNrrd(const std::filesystem::path& path, const LoadOptions& options = {});
Volume loadMetaImage(const std::filesystem::path& path, const LoadOptions& options = {});
Volume loadRaw(const std::filesystem::path& path, const RawOptions& raw, const LoadOptions& options = {});
/// A multi-page image file (one page per slice) or several single-page files, in the given order.
Volume loadImageStack(const std::vector<std::filesystem::path>& files, const LoadOptions& options = {});

/// The encoding of a written NRRD payload.
enum class NrrdEncoding { Raw, Gzip };
/// How saveNrrd writes.
struct NrrdWriteOptions {
  NrrdEncoding encoding = NrrdEncoding::Raw;
  /// Write a detached header: `path` (.nhdr) plus `path` with .raw or .raw.gz for the data.
  bool detached = false;
};
void saveNrrd(const Volume& volume, const std::filesystem::path& path, const NrrdWriteOptions& options = {});

}  // namespace tilecast
