// Checks of a DICOM file's encoding made before GDCM reads it. Debian's GDCM asserts (aborting
// the process) on some malformed meta groups and sequences, and allocates and zeroes whatever
// length an element declares before it finds the file too short (1.7 GB for a 2 KB file). These
// walks read the file as GDCM will and throw a VolumeError naming the file, the element, its byte
// offset and what was expected instead. Internal to io/dicom_*.cpp.
#pragma once

#include <cstdint>
#include <filesystem>

namespace tilecast::io {

namespace fs = std::filesystem;

// Where the data set starts and how GDCM will decode it.
struct DataSetLayout {
  std::uint64_t offset = 0;  // past the preamble and the meta group
  bool explicitVr = true;
  bool bigEndian = false;
  bool known = true;  // false: an encoding GDCM does not read (e.g. implicit VR big endian)
};

// Walks the File Meta Information group (0002) as GDCM will read it and throws a VolumeError
// on what GDCM would assert on (and so abort the process) instead of failing: an element whose
// header or value runs past the end of the file, a sequence or an undefined length in the group,
// a file that ends with the group; also on a VR that is not one (in an explicit group), a missing
// or unknown TransferSyntaxUID, a deflated data set (see checkDataSet), and a file starting with
// a command element (0000,xxxx). Without a meta group, the layout is GDCM's guess from the first
// element.
DataSetLayout checkFileMeta(const fs::path& file);

// Walks the data set's elements as GDCM will read them, into sequences (explicit SQ, undefined
// lengths, UN of undefined length as implicit VR, and defined-length values that GDCM decodes as
// sequences on demand), their items and encapsulated pixel data fragments. Throws a VolumeError
// on a length that runs past the end of the file or of the enclosing defined-length sequence or
// item, on what GDCM asserts on (an undefined length on a VR other than SQ or UN, an item or a
// sequence delimiter where no sequence is open, a sequence as PixelData), on nesting deeper
// than 32 sequences and on more than 2^24 elements. Not for deflated data sets, which
// checkFileMeta refuses: their lengths could only be checked after inflating the whole data set.
// Of GDCM's fallbacks for broken files it follows its two length corrections and the reading of
// an element without a VR in an explicit data set as implicit VR; a file only GDCM's other
// fallbacks read (16-bit lengths after a non-VR, Philips' byte-swapped sequences) may be refused.
void checkDataSet(const fs::path& file, const DataSetLayout& layout);

// Both, as DicomObject::open and looksLikeDicom call them before GDCM.
DataSetLayout checkEncoding(const fs::path& file);

}  // namespace tilecast::io
