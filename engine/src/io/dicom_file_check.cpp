#include "io/dicom_file_check.hpp"

#include <gdcmDict.h>
#include <gdcmDicts.h>
#include <gdcmGlobal.h>
#include <gdcmTransferSyntax.h>
#include <gdcmVR.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "io/dicom_object.hpp"
#include "io/io_util.hpp"

namespace tilecast::io {

namespace {

// The file's bytes by offset, read in blocks: the walks read small headers in file order and
// jump over values, so most reads are served from the block already read.
class FileBytes {
 public:
  explicit FileBytes(const fs::path& file) : m_in(file, std::ios::binary) {
    if (!m_in) throw VolumeError(file, "", "cannot open the file");
    m_size = fileSize(file, file, "");
  }
  std::uint64_t size() const { return m_size; }
  std::uint64_t remaining(std::uint64_t at) const { return at < m_size ? m_size - at : 0; }

  // False unless all of [at, at + n) is in the file.
  bool read(std::uint64_t at, unsigned char* out, std::size_t n) {
    if (n > kBlockBytes || remaining(at) < n) return false;
    if (at < m_blockAt || at + n > m_blockAt + m_block.size()) {
      m_block.resize(std::size_t(std::min<std::uint64_t>(kBlockBytes, m_size - at)));
      m_in.clear();
      m_in.seekg(std::streamoff(at));
      m_in.read(reinterpret_cast<char*>(m_block.data()), std::streamsize(m_block.size()));
      if (m_in.gcount() != std::streamsize(m_block.size())) {
        m_block.clear();
        return false;
      }
      m_blockAt = at;
    }
    std::memcpy(out, m_block.data() + (at - m_blockAt), n);
    return true;
  }

 private:
  static constexpr std::size_t kBlockBytes = 64 << 10;
  std::ifstream m_in;
  std::uint64_t m_size = 0;
  std::vector<unsigned char> m_block;
  std::uint64_t m_blockAt = 0;
};

std::uint16_t u16(const unsigned char* p, bool bigEndian = false) {
  return bigEndian ? std::uint16_t(p[0] << 8 | p[1]) : std::uint16_t(p[0] | p[1] << 8);
}
std::uint32_t u32(const unsigned char* p, bool bigEndian = false) {
  const std::uint32_t first = u16(p, bigEndian), second = u16(p + 2, bigEndian);
  return bigEndian ? first << 16 | second : second << 16 | first;
}

constexpr std::uint32_t kUndefinedLength = 0xFFFFFFFFu;
constexpr std::uint16_t kItemGroup = 0xFFFE;
constexpr std::uint16_t kItem = 0xE000, kItemDelimiter = 0xE00D, kSequenceDelimiter = 0xE0DD;

// "TransferSyntaxUID (0002,0010)", from GDCM's dictionary; the tag alone when it has no keyword.
std::string elementName(std::uint16_t group, std::uint16_t element) {
  const char* keyword = gdcm::Global::GetInstance().GetDicts().GetDictEntry(gdcm::Tag(group, element)).GetKeyword();
  std::string name = tagName({group, element, keyword ? keyword : ""});
  return name[0] == ' ' ? name.substr(1) : name;
}

// One element's header as GDCM reads it. Items and delimiters (FFFE,xxxx) have a 32-bit length
// and no VR in every encoding; an explicit-VR element whose VR bytes are not a VR is read as
// implicit VR, as GDCM's fallback for files that mix the two does.
struct ElementHeader {
  std::uint64_t at = 0, valueAt = 0;
  std::uint16_t group = 0, element = 0;
  char vrBytes[2] = {};
  gdcm::VR::VRType vr = gdcm::VR::INVALID;  // INVALID: none in the file
  std::uint32_t length = 0;

  bool is(std::uint16_t g, std::uint16_t e) const { return group == g && element == e; }
  std::uint64_t end() const { return valueAt + length; }
  std::string atByte() const { return " (at byte " + std::to_string(at) + ")"; }
};

enum class HeaderRead { Ok, NoTag, Truncated };

HeaderRead readHeader(FileBytes& bytes, std::uint64_t at, bool explicitVr, bool bigEndian, ElementHeader& h) {
  unsigned char b[12];
  h = ElementHeader{};
  h.at = at;
  if (!bytes.read(at, b, 4)) return HeaderRead::NoTag;
  h.group = u16(b, bigEndian), h.element = u16(b + 2, bigEndian);
  std::size_t header = 8;
  if (explicitVr && h.group != kItemGroup) {
    if (!bytes.read(at + 4, b + 4, 2)) return HeaderRead::Truncated;
    h.vrBytes[0] = char(b[4]), h.vrBytes[1] = char(b[5]);
    h.vr = gdcm::VR::GetVRTypeFromFile(h.vrBytes);
    if (h.vr & gdcm::VR::VL32) header = 12;
  }
  if (!bytes.read(at, b, header)) return HeaderRead::Truncated;
  const bool vr16 = h.vr != gdcm::VR::INVALID && header == 8;
  h.length = header == 12 ? u32(b + 8, bigEndian) : vr16 ? u16(b + 6, bigEndian) : u32(b + 4, bigEndian);
  h.valueAt = at + header;
  return HeaderRead::Ok;
}

// GDCM's guess for a file without a meta group (FileMetaInformation::ReadCompat): little endian
// when the first group reads 0008 (or its element is a private creator's), big endian when it
// reads 0800; explicit VR when a VR follows the tag.
DataSetLayout guessedLayout(FileBytes& bytes, std::uint64_t at) {
  DataSetLayout layout;
  layout.offset = at;
  unsigned char b[6];
  if (!bytes.read(at, b, 6)) return layout.known = false, layout;
  const char vr[3] = {char(b[4]), char(b[5]), 0};
  const bool hasVr = gdcm::VR::GetVRType(vr) != gdcm::VR::VR_END;
  const std::uint16_t group = u16(b), element = u16(b + 2);
  layout.explicitVr = hasVr;
  if (group == 0x0800)
    layout.bigEndian = true;
  else if (group != 0x0008 && element != 0x0010)
    layout.bigEndian = group > 0xFF || element > 0xFF;
  // GDCM refuses implicit VR big endian, and gives up on an unknown first element without a VR.
  layout.known = hasVr || !layout.bigEndian;
  if (!hasVr && group != 0x0008 && group != 0x0800 && element != 0x0010) layout.known = false;
  return layout;
}

// The data set's walk: a cursor over the file, the bound of the scope it is in, and the path of
// sequences and items to it, which an error names (built only then, the walk runs on every file).
class DataSetWalk {
 public:
  DataSetWalk(const fs::path& file, FileBytes& bytes, bool bigEndian)
      : m_file(file), m_bytes(bytes), m_bigEndian(bigEndian) {}

  void run(const DataSetLayout& layout) {
    m_pos = layout.offset;
    dataSet({m_bytes.size(), Bound::File}, layout.explicitVr, false);
  }

 private:
  static constexpr std::size_t kMaxDepth = 32;
  static constexpr std::uint64_t kMaxElements = std::uint64_t(1) << 24;

  // The end of the innermost defined length around the cursor, and what it belongs to.
  struct Bound {
    enum Kind { File, Sequence, Item };
    std::uint64_t end;
    Kind kind;
    std::string what() const {
      const std::string ends = " (ends at byte " + std::to_string(end) + ")";
      return kind == File ? "the file" : kind == Sequence ? "its sequence" + ends : "its item" + ends;
    }
  };
  struct Step {
    std::uint16_t group, element;
    int item;
  };

  // "ROIContourSequence (3006,0039)[2] > ContourData (3006,0050)": the element, inside the
  // sequences and items the cursor is in; `suffix` names an item or fragment of it.
  std::string field(const ElementHeader* h, const std::string& suffix = "") const {
    std::string out;
    for (const Step& s : m_path) {
      out += elementName(s.group, s.element) + "[" + std::to_string(s.item) + "]";
      if (&s != &m_path.back() || h) out += " > ";
    }
    return out + (h ? elementName(h->group, h->element) : "") + suffix;
  }
  [[noreturn]] void refuse(const std::string& where, const std::string& message) const {
    throw VolumeError(m_file, where, message);
  }

  // Reads the header at the cursor; false at the end of the file where the data set may end.
  bool next(ElementHeader& h, bool explicitVr, const Bound& bound, bool mayEnd) {
    if (++m_elements > kMaxElements)
      refuse(field(nullptr), "more than " + std::to_string(kMaxElements) + " elements (at byte " +
                                 std::to_string(m_pos) + "); refused as hostile");
    const HeaderRead read = readHeader(m_bytes, m_pos, explicitVr, m_bigEndian, h);
    if (read == HeaderRead::NoTag && mayEnd && m_bytes.remaining(m_pos) < 4) return false;
    if (read == HeaderRead::NoTag)
      refuse(field(nullptr), "the file ends at byte " + std::to_string(m_pos) +
                                 ", where an element, an item or a delimiter belongs: it is truncated");
    if (read == HeaderRead::Truncated)
      refuse(field(&h), "the file ends inside the element's header" + h.atByte() + ": it is truncated");
    if (h.valueAt > bound.end)
      refuse(field(&h), "the element's header" + h.atByte() + " runs past the end of " + bound.what());
    return true;
  }

  // `named` and `suffix` name the element, item or fragment as field() does.
  void requireFits(const ElementHeader& h, const Bound& bound, const ElementHeader* named,
                   const std::string& suffix = "") const {
    if (h.length > bound.end - h.valueAt)
      refuse(field(named, suffix), "declares " + std::to_string(h.length) + " bytes" + h.atByte() + " but only " +
                                    std::to_string(bound.end - h.valueAt) + " remain in " + bound.what() +
                                    ": the file is corrupt or truncated");
  }

  // GDCM reads a defined-length value of implicit VR (and of VR UN) as bytes, and decodes it as
  // an implicit-VR sequence when asked for its items: walk it as one when it is one, by an item
  // at its start and the dictionary (SQ, or a tag it does not know).
  bool decodesAsSequence(const ElementHeader& h) {
    unsigned char b[4];
    if (h.length < 8 || h.is(0x7FE0, 0x0010) || !m_bytes.read(h.valueAt, b, 4)) return false;
    if (u16(b, m_bigEndian) != kItemGroup || u16(b + 2, m_bigEndian) != kItem) return false;
    const gdcm::VR vr = gdcm::Global::GetInstance().GetDicts().GetDictEntry(gdcm::Tag(h.group, h.element)).GetVR();
    return vr == gdcm::VR::SQ || vr == gdcm::VR::INVALID || vr == gdcm::VR::UN;
  }

  // The elements from the cursor to `bound`; in an undefined-length item, up to its delimiter.
  void dataSet(const Bound& bound, bool explicitVr, bool untilDelimiter) {
    ElementHeader h;
    while (m_pos < bound.end || untilDelimiter) {
      if (!next(h, explicitVr, bound, !untilDelimiter)) return;
      if (h.group == kItemGroup) {
        m_pos = h.valueAt;
        if (h.element == kItemDelimiter && untilDelimiter) return;
        // GDCM skips a stray item delimiter (ignoring its length) and fails or asserts on the rest.
        if (h.element == kItemDelimiter) continue;
        refuse(field(&h), std::string(h.element == kItem ? "an item" : "a delimiter") + h.atByte() +
                              " where a data element belongs (no sequence is open)");
      }
      // GDCM's corrections of two writers' length bugs (Implicit/ExplicitDataElement::ReadValue).
      if (!explicitVr && h.length == 13 && !h.is(0x0008, 0x0070) && !h.is(0x0008, 0x0080)) h.length = 10;
      if (h.vr == gdcm::VR::UL && h.length == 6 && h.group == 0x0009) h.length = 4;
      // Implicit VR here: an implicit data set, or GDCM's fallback for an element without a VR.
      const bool implicitHere = !explicitVr || h.vr == gdcm::VR::INVALID;
      // A sequence's items are encoded as the data set, but those of UN in implicit VR (CP-246).
      const bool nestedExplicit = explicitVr && h.vr != gdcm::VR::UN;
      const bool pixelData = h.is(0x7FE0, 0x0010);
      if (h.length == kUndefinedLength) {
        m_pos = h.valueAt;
        if (pixelData && (implicitHere || h.vr & (gdcm::VR::OB | gdcm::VR::OW | gdcm::VR::UN)))
          fragments(h, bound);
        else if (pixelData || !(implicitHere || h.vr == gdcm::VR::SQ || h.vr == gdcm::VR::UN))
          refuse(field(&h), "has an undefined length" + h.atByte() + " with VR " + std::string(h.vrBytes, 2) +
                                "; only a sequence (SQ or UN) or encapsulated PixelData may");
        else
          sequence(h, bound, true, nestedExplicit);
        continue;
      }
      requireFits(h, bound, &h);
      m_pos = h.valueAt;
      if (h.vr == gdcm::VR::SQ && pixelData) refuse(field(&h), "is a sequence (SQ)" + h.atByte() + "; expected pixels");
      if (h.vr == gdcm::VR::SQ || ((implicitHere || h.vr == gdcm::VR::UN) && decodesAsSequence(h)))
        sequence(h, {h.end(), Bound::Sequence}, false, h.vr == gdcm::VR::SQ);
      m_pos = h.end();
    }
  }

  // The items of `sq` from the cursor: up to `bound` for a defined length, else up to the
  // sequence delimiter.
  void sequence(const ElementHeader& sq, const Bound& bound, bool undefined, bool explicitVr) {
    if (m_path.size() >= kMaxDepth)
      refuse(field(&sq), "is nested " + std::to_string(m_path.size() + 1) + " sequences deep" + sq.atByte() +
                             ", more than the " + std::to_string(kMaxDepth) + " this reader follows");
    m_path.push_back({sq.group, sq.element, 0});
    ElementHeader h;
    for (int index = 0; undefined || m_pos < bound.end; ++index) {
      m_path.back().item = index;
      next(h, explicitVr, bound, false);
      m_pos = h.valueAt;
      if (undefined && h.is(kItemGroup, kSequenceDelimiter)) break;
      if (!h.is(kItemGroup, kItem))
        refuse(field(nullptr), "expected an item (FFFE,E000)" + h.atByte() + ", found " +
                                   elementName(h.group, h.element));
      if (h.length == kUndefinedLength) {
        dataSet(bound, explicitVr, true);
      } else {
        requireFits(h, bound, nullptr);
        dataSet({h.end(), Bound::Item}, explicitVr, false);
      }
    }
    m_path.pop_back();
  }

  // Encapsulated pixel data: the offset table and the fragments, each an item, up to the
  // sequence delimiter. GDCM keeps fragments that end with the file without a delimiter.
  void fragments(const ElementHeader& pixelData, const Bound& bound) {
    ElementHeader h;
    for (int index = 0;; ++index) {
      if (m_pos == m_bytes.size() && index > 0) return;
      next(h, false, bound, false);
      m_pos = h.valueAt;
      if (h.is(kItemGroup, kSequenceDelimiter)) return;
      const std::string fragment = " fragment " + std::to_string(index);
      if (!h.is(kItemGroup, kItem))
        refuse(field(&pixelData, fragment),
               "expected a fragment (FFFE,E000)" + h.atByte() + ", found " + elementName(h.group, h.element));
      requireFits(h, bound, &pixelData, fragment);
      m_pos = h.end();
    }
  }

  const fs::path& m_file;
  FileBytes& m_bytes;
  bool m_bigEndian;
  std::uint64_t m_pos = 0;
  std::uint64_t m_elements = 0;
  std::vector<Step> m_path;
};

DataSetLayout checkFileMeta(const fs::path& file, FileBytes& bytes) {
  const std::string group2 = "File Meta Information (0002,xxxx)";
  auto fail = [&](const std::string& field, const std::string& message) { throw VolumeError(file, field, message); };

  // GDCM takes the first 132 bytes as the preamble when they end in "DICM", else starts at 0.
  unsigned char b[4];
  std::uint64_t pos = 0;
  if (bytes.read(128, b, 4) && std::memcmp(b, "DICM", 4) == 0) pos = 132;
  if (!bytes.read(pos, b, 4)) return {pos, true, false, false};  // no first tag: GDCM refuses the file
  // GDCM reads a leading command element (0000,xxxx), which no file holds, by a guess of its
  // encoding that it asserts on when the guess is wrong.
  if (u16(b) == 0x0000)
    fail("", "starts with the command element " + tagName({0, u16(b + 2), ""}).substr(1) +
                 "; expected the meta group (0002,xxxx) or a data element");
  if (u16(b) != 0x0002) return guessedLayout(bytes, pos);  // no meta group: GDCM guesses as well

  // Explicit VR little endian, as the standard requires, when the first element has a VR GDCM
  // knows; else GDCM reads the group as implicit VR little endian (old GE files), and so do we.
  char firstVr[2];
  if (!bytes.read(pos + 4, reinterpret_cast<unsigned char*>(firstVr), 2))
    fail(group2, "the file ends inside the group's first element");
  const bool explicitVr = gdcm::VR::IsValid(firstVr);
  ElementHeader h;
  std::string transferSyntax;
  bool hasTransferSyntax = false;
  while (true) {
    const HeaderRead read = readHeader(bytes, pos, explicitVr, false, h);
    if (read == HeaderRead::NoTag)
      fail(group2, "the file ends " + std::string(pos == bytes.size() ? "right after" : "inside") +
                       " the group (at byte " + std::to_string(pos) + "); expected the data set to follow it");
    if (h.group != 0x0002) break;
    const std::string name = elementName(h.group, h.element);
    if (read == HeaderRead::Truncated) fail(name, "the file ends inside the element's header" + h.atByte());
    if (explicitVr && !gdcm::VR::IsValid(h.vrBytes)) {
      char code[8];
      std::snprintf(code, sizeof code, "%02X %02X", unsigned(std::uint8_t(h.vrBytes[0])),
                    unsigned(std::uint8_t(h.vrBytes[1])));
      fail(name, std::string("VR bytes ") + code + h.atByte() +
                     " are not a value representation; the group must be explicit VR little endian");
    }
    if (h.vr == gdcm::VR::SQ) fail(name, "is a sequence (SQ)" + h.atByte() + "; expected a plain value in the meta group");
    if (h.length == kUndefinedLength) fail(name, "has an undefined length" + h.atByte() + "; expected an explicit one");
    if (h.length > bytes.remaining(h.valueAt))
      fail(name, "declares a value of " + std::to_string(h.length) + " bytes" + h.atByte() + " but only " +
                     std::to_string(bytes.remaining(h.valueAt)) +
                     " remain in the file: the meta group is corrupt or truncated");
    if (h.element == 0x0010 && !hasTransferSyntax) {
      hasTransferSyntax = true;
      if (h.length > 64) fail(name, std::to_string(h.length) + " bytes long; expected a UID of at most 64");
      transferSyntax.resize(h.length);
      bytes.read(h.valueAt, reinterpret_cast<unsigned char*>(transferSyntax.data()), h.length);
    }
    pos = h.end();
  }
  const std::string tsName = elementName(0x0002, 0x0010);
  if (!hasTransferSyntax) fail(tsName, "missing from the meta group (required: it states how the data set is encoded)");
  // As GDCM compares it: up to the first NUL, without trailing spaces.
  const std::string uid = transferSyntax.c_str();
  const gdcm::TransferSyntax ts = gdcm::TransferSyntax::GetTSType(uid.c_str());
  if (ts == gdcm::TransferSyntax::TS_END)
    fail(tsName, "'" + uid + "' is not a transfer syntax UID GDCM knows (e.g. 1.2.840.10008.1.2.1)");
  if (ts == gdcm::TransferSyntax::DeflatedExplicitVRLittleEndian)
    fail(tsName, "'" + uid + "' (Deflated Explicit VR Little Endian) is not supported: the data set is compressed "
                             "as a whole, so the lengths its elements declare cannot be checked against the file "
                             "before GDCM inflates it and allocates them");
  DataSetLayout layout;
  layout.offset = pos;
  layout.explicitVr = ts.GetNegociatedType() == gdcm::TransferSyntax::Explicit;
  layout.bigEndian = ts.GetSwapCode() == gdcm::SwapCode::BigEndian;
  layout.known = layout.explicitVr || !layout.bigEndian;  // GDCM refuses implicit VR big endian
  return layout;
}

}  // namespace

DataSetLayout checkFileMeta(const fs::path& file) {
  FileBytes bytes(file);
  return checkFileMeta(file, bytes);
}

void checkDataSet(const fs::path& file, const DataSetLayout& layout) {
  if (!layout.known) return;
  FileBytes bytes(file);
  DataSetWalk(file, bytes, layout.bigEndian).run(layout);
}

DataSetLayout checkEncoding(const fs::path& file) {
  FileBytes bytes(file);
  const DataSetLayout layout = checkFileMeta(file, bytes);
  if (layout.known) DataSetWalk(file, bytes, layout.bigEndian).run(layout);
  return layout;
}

}  // namespace tilecast::io
