#include "io/dicom_object.hpp"

#include <gdcmDict.h>
#include <gdcmDicts.h>
#include <gdcmGlobal.h>
#include <gdcmReader.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmStringFilter.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>
#include <gdcmUIDs.h>
#include <gdcmVR.h>

#include <cstdio>
#include <mutex>

#include "io/dicom_file_check.hpp"
#include "io/io_util.hpp"

namespace tilecast::io {

namespace {

gdcm::Tag toGdcm(const DicomTag& t) { return gdcm::Tag(t.group, t.element); }

// GDCM prints warnings for every oddity of a file to std::cerr; the loaders report what matters
// in their own errors, so its chatter is switched off once for the process.
void silenceGdcm() {
  static std::once_flag once;
  std::call_once(once, [] {
    gdcm::Trace::SetDebug(false);
    gdcm::Trace::SetWarning(false);
    gdcm::Trace::SetError(false);
  });
}

std::string stripPadding(std::string s) {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  std::size_t start = 0;
  while (start < s.size() && s[start] == ' ') ++start;
  return s.substr(start);
}

std::vector<std::string> splitValues(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    std::size_t end = s.find('\\', start);
    out.push_back(std::string(trim(std::string_view(s).substr(start, end - start))));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

}  // namespace

std::string tagName(const DicomTag& tag) {
  char buf[16];
  std::snprintf(buf, sizeof buf, " (%04X,%04X)", unsigned(tag.group), unsigned(tag.element));
  return std::string(tag.keyword) + buf;
}

bool looksLikeDicom(const fs::path& file) {
  std::string head = readPrefix(file, 132);
  if (head.size() == 132 && head.compare(128, 4, "DICM") == 0) return true;
  if (head.size() < 8) return false;
  unsigned group = unsigned(static_cast<unsigned char>(head[0])) | unsigned(static_cast<unsigned char>(head[1])) << 8;
  if (group != 0x0002 && group != 0x0008) return false;
  // A malformed meta group still marks a DICOM file: the loader then reports what is wrong.
  DataSetLayout layout;
  try {
    layout = checkFileMeta(file);
  } catch (const VolumeError&) {
    return true;
  }
  // So does a malformed data set after one; without one (offset 0 here) GDCM would only have
  // guessed its encoding, and a file the walk refuses is as likely no DICOM at all.
  try {
    checkDataSet(file, layout);
  } catch (const VolumeError&) {
    return layout.offset > 0;
  }
  silenceGdcm();
  gdcm::Reader reader;
  reader.SetFileName(file.string().c_str());
  return reader.ReadUpToTag(gdcm::Tag(0x0008, 0x0060));
}

DicomAttributes::DicomAttributes(const gdcm::DataSet& dataSet, fs::path file, std::string where)
    : m_dataSet(&dataSet), m_file(std::move(file)), m_where(std::move(where)) {}

const gdcm::DataElement* DicomAttributes::find(const DicomTag& tag) const {
  gdcm::Tag t = toGdcm(tag);
  if (!m_dataSet->FindDataElement(t)) return nullptr;
  return &m_dataSet->GetDataElement(t);
}

bool DicomAttributes::has(const DicomTag& tag) const { return find(tag) != nullptr; }

void DicomAttributes::fail(const DicomTag& tag, const std::string& message) const {
  throw VolumeError(m_file, field(tag), message);
}

std::optional<std::string> DicomAttributes::text(const DicomTag& tag) const {
  const gdcm::DataElement* de = find(tag);
  if (!de) return std::nullopt;
  if (de->IsEmpty()) return std::string();
  // Implicit-VR and UN elements take their VR from the dictionary.
  gdcm::VR vr = de->GetVR();
  if (vr == gdcm::VR::INVALID || vr == gdcm::VR::UN)
    vr = gdcm::Global::GetInstance().GetDicts().GetDictEntry(toGdcm(tag)).GetVR();
  if (vr & gdcm::VR::VRASCII) {
    const gdcm::ByteValue* bv = de->GetByteValue();
    if (!bv) fail(tag, "has no readable value");
    return stripPadding(std::string(bv->GetPointer(), std::uint32_t(bv->GetLength())));
  }
  // Binary values (US, UL, ...) through GDCM's string filter, which knows the file's byte order;
  // it looks the element up in the file, so it serves the top level only.
  if (!m_gdcmFile) fail(tag, "a binary value inside a sequence is not supported");
  gdcm::StringFilter filter;
  filter.SetFile(*m_gdcmFile);
  return stripPadding(filter.ToString(toGdcm(tag)));
}

std::string DicomAttributes::requireText(const DicomTag& tag) const {
  std::optional<std::string> t = text(tag);
  if (!t) fail(tag, "missing (required)");
  if (t->empty()) fail(tag, "present but empty (a value is required)");
  return *t;
}

std::optional<double> DicomAttributes::number(const DicomTag& tag) const {
  std::optional<std::string> t = text(tag);
  if (!t || t->empty()) return std::nullopt;
  return parseDouble(*t, m_file, field(tag));
}

double DicomAttributes::requireNumber(const DicomTag& tag) const {
  return parseDouble(requireText(tag), m_file, field(tag));
}

std::vector<double> DicomAttributes::requireNumbers(const DicomTag& tag, std::size_t count) const {
  std::string t = requireText(tag);
  std::vector<std::string> values = splitValues(t);
  if (count > 0 && values.size() != count)
    fail(tag, "expected " + std::to_string(count) + " numbers, got '" + t.substr(0, 200) + "'");
  std::vector<double> out;
  out.reserve(values.size());
  for (const std::string& v : values) {
    double d = parseDouble(v, m_file, field(tag));
    if (!std::isfinite(d)) fail(tag, "value '" + v + "' is not finite");
    out.push_back(d);
  }
  return out;
}

std::int64_t DicomAttributes::requireInteger(const DicomTag& tag) const {
  return parseInt(requireText(tag), m_file, field(tag));
}

std::optional<std::int64_t> DicomAttributes::integer(const DicomTag& tag) const {
  std::optional<std::string> t = text(tag);
  if (!t || t->empty()) return std::nullopt;
  return parseInt(*t, m_file, field(tag));
}

std::vector<DicomAttributes> DicomAttributes::items(const DicomTag& sequence) const {
  const gdcm::DataElement* de = find(sequence);
  if (!de || de->IsEmpty()) return {};
  gdcm::SmartPointer<gdcm::SequenceOfItems> sq = de->GetValueAsSQ();
  if (!sq) fail(sequence, "is not a sequence of items");
  // The SmartPointer may own a sequence decoded from a UN element; keep it alive with the items.
  auto owner = std::shared_ptr<const void>(sq.GetPointer(), [sq](const void*) mutable { sq = nullptr; });
  std::vector<DicomAttributes> out;
  for (gdcm::SequenceOfItems::SizeType i = 1; i <= sq->GetNumberOfItems(); ++i) {
    DicomAttributes item(sq->GetItem(i).GetNestedDataSet(), m_file,
                         m_where + sequence.keyword + "[" + std::to_string(i - 1) + "] > ");
    item.m_keepAlive = owner;
    out.push_back(std::move(item));
  }
  return out;
}

DicomObject DicomObject::open(const fs::path& file, bool withPixels) {
  silenceGdcm();
  // Before GDCM, which aborts the process on some malformed files and allocates what others
  // declare; GDCM also reads a file that ends inside its pixel data without failing (it only
  // warns, and keeps the declared length), which the walk refuses as well.
  checkEncoding(file);
  auto readerFor = [&] {
    auto reader = std::make_unique<gdcm::Reader>();
    reader->SetFileName(file.string().c_str());
    return reader;
  };
  const gdcm::Tag pixelData(0x7FE0, 0x0010);
  DicomObject obj;
  obj.m_file = file;
  obj.m_reader = readerFor();
  if (withPixels ? obj.m_reader->Read() : obj.m_reader->ReadUpToTag(pixelData)) {
    obj.m_attributes = std::make_unique<DicomAttributes>(obj.dataSet(), file);
    obj.m_attributes->m_gdcmFile = &obj.m_reader->GetFile();
    return obj;
  }
  // A file whose header parses but whose pixel data does not is truncated or corrupt there.
  if (withPixels && readerFor()->ReadUpToTag(pixelData))
    throw VolumeError(file, tagName(tags::kPixelData),
                      "the header parses but the pixel data does not: the file is truncated or corrupt");
  throw VolumeError(file, "", "not a readable DICOM file (GDCM could not parse its data set)");
}
DicomObject::DicomObject(DicomObject&&) noexcept = default;
DicomObject& DicomObject::operator=(DicomObject&&) noexcept = default;
DicomObject::~DicomObject() = default;

const gdcm::DataSet& DicomObject::dataSet() const { return m_reader->GetFile().GetDataSet(); }

TransferSyntaxInfo DicomObject::transferSyntax() const {
  gdcm::TransferSyntax ts = m_reader->GetFile().GetHeader().GetDataSetTransferSyntax();
  TransferSyntaxInfo info;
  const char* uid = ts.GetString();
  info.uid = uid ? uid : "";
  gdcm::UIDs names;
  info.name = names.SetFromUID(info.uid.c_str()) && names.GetName() ? names.GetName() : info.uid;
  info.encapsulated = ts.IsEncapsulated();
  info.bigEndian = ts.GetSwapCode() == gdcm::SwapCode::BigEndian;
  return info;
}

}  // namespace tilecast::io
