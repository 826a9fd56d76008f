// MetaImage (ITK / VTK MetaIO): .mhd headers with a separate data file and .mha files with the
// data after the header. Keys are matched without regard to case, as MetaIO writers vary.
#include <map>

#include "io/io_util.hpp"

namespace tilecast {

namespace {

constexpr std::size_t kMaxHeaderBytes = std::size_t{1} << 20;

struct Entry {
  std::string key;  // as written, for messages
  std::string value;
};

struct MetaHeader {
  std::map<std::string, Entry> fields;  // by lower-case key
  std::uint64_t dataStart = 0;          // just after the ElementDataFile line
};

MetaHeader readHeader(const std::filesystem::path& path) {
  std::string text = io::readPrefix(path, kMaxHeaderBytes);
  MetaHeader header;
  std::size_t pos = 0;
  for (int lineNo = 1; pos < text.size(); ++lineNo) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string::npos && text.size() == kMaxHeaderBytes) break;
    std::size_t next = eol == std::string::npos ? text.size() : eol + 1;
    std::string_view line = io::trim(std::string_view(text).substr(pos, next - pos));
    pos = next;
    if (line.empty() || line.front() == '#') continue;
    std::size_t eq = line.find('=');
    if (eq == std::string_view::npos)
      throw VolumeError(path, "",
                        "line " + std::to_string(lineNo) + " is not 'Key = Value': '" +
                            std::string(line.substr(0, 80)) + "'");
    std::string key(io::trim(line.substr(0, eq)));
    std::string lower = io::toLower(key);
    if (!header.fields.emplace(lower, Entry{key, std::string(io::trim(line.substr(eq + 1)))}).second)
      throw VolumeError(path, key, "given twice");
    // MetaIO requires ElementDataFile to be the last key; for LOCAL data the bytes follow it.
    if (lower == "elementdatafile") {
      header.dataStart = pos;
      return header;
    }
  }
  throw VolumeError(path, "ElementDataFile", "missing; it must be the last line of the header");
}

// The first of the aliases present, with the name to blame in messages.
const Entry* findAny(const MetaHeader& h, std::initializer_list<const char*> keys) {
  for (const char* k : keys)
    if (auto it = h.fields.find(io::toLower(k)); it != h.fields.end()) return &it->second;
  return nullptr;
}

bool parseBool(const std::filesystem::path& path, const Entry& e) {
  std::string v = io::toLower(e.value);
  if (v == "true" || v == "1") return true;
  if (v == "false" || v == "0") return false;
  throw VolumeError(path, e.key, "expected True or False, got '" + e.value + "'");
}

io::ElementType parseElementType(const std::filesystem::path& path, const Entry& e) {
  using E = io::ElementType;
  static const std::map<std::string, E> kTypes = {
      {"MET_CHAR", E::I8},
      {"MET_UCHAR", E::U8},
      {"MET_SHORT", E::I16},
      {"MET_USHORT", E::U16},
      {"MET_INT", E::I32},
      {"MET_UINT", E::U32},
      // MetaIO defines MET_LONG and MET_ULONG as 4 bytes on every platform.
      {"MET_LONG", E::I32},
      {"MET_ULONG", E::U32},
      {"MET_LONG_LONG", E::I64},
      {"MET_ULONG_LONG", E::U64},
      {"MET_FLOAT", E::F32},
      {"MET_DOUBLE", E::F64}};
  auto it = kTypes.find(e.value);
  if (it == kTypes.end())
    throw VolumeError(
        path, e.key,
        "unknown or unsupported element type '" + e.value + "' (scalar MET_CHAR … MET_DOUBLE only)");
  return it->second;
}

Grid buildGrid(const std::filesystem::path& path, const MetaHeader& h, io::FieldNames& names) {
  if (const Entry* e = findAny(h, {"ObjectType"}); e && !io::iequals(e->value, "Image"))
    throw VolumeError(path, e->key, "only Image objects are supported, got '" + e->value + "'");
  const Entry* nd = findAny(h, {"NDims"});
  if (!nd) throw VolumeError(path, "NDims", "missing (required)");
  std::int64_t ndims = io::parseInt(nd->value, path, nd->key);
  if (ndims != 2 && ndims != 3) throw VolumeError(path, nd->key, "must be 2 or 3, got " + nd->value);
  std::size_t n = std::size_t(ndims);

  const Entry* dimSize = findAny(h, {"DimSize"});
  if (!dimSize) throw VolumeError(path, "DimSize", "missing (required)");
  std::vector<std::int64_t> dims = io::parseInts(dimSize->value, n, path, dimSize->key);
  Grid grid;
  for (std::size_t a = 0; a < n; ++a) grid.dims[a] = dims[a];
  if (n == 2) grid.dims[2] = 1;

  if (const Entry* e = findAny(h, {"ElementSpacing", "ElementSize"})) {
    names.spacings = e->key;
    std::vector<double> s = io::parseDoubles(e->value, n, path, e->key);
    for (std::size_t a = 0; a < n; ++a) grid.spacingMm[int(a)] = s[a];
  }
  if (const Entry* e = findAny(h, {"Offset", "Position", "Origin"})) {
    names.origin = e->key;
    std::vector<double> o = io::parseDoubles(e->value, n, path, e->key);
    for (std::size_t a = 0; a < n; ++a) grid.originMm[int(a)] = o[a];
    grid.hasPatientSpace = true;
  }
  if (const Entry* e = findAny(h, {"TransformMatrix", "Rotation", "Orientation"})) {
    names.directions = e->key;
    std::vector<double> m = io::parseDoubles(e->value, n * n, path, e->key);
    // As in ITK: each consecutive group of n numbers is the direction of one axis.
    std::array<Vec3, 3> columns{Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}};
    for (std::size_t a = 0; a < n; ++a) {
      Vec3 c;
      for (std::size_t r = 0; r < n; ++r) c[int(r)] = m[a * n + r];
      if (!(length(c) > 0) || !std::isfinite(length(c)))
        throw VolumeError(path, e->key, "axis " + std::to_string(a) + " has a zero or non-finite direction");
      columns[a] = normalize(c);
    }
    grid.direction = Mat3::fromColumns(columns[0], columns[1], columns[2]);
    grid.hasPatientSpace = true;
  }
  return grid;
}

io::PayloadSpec buildPayload(const std::filesystem::path& path, const MetaHeader& h,
                             const io::FieldNames& names) {
  io::PayloadSpec spec;
  spec.headerFile = path;
  spec.fields = names;
  const Entry* type = findAny(h, {"ElementType"});
  if (!type) throw VolumeError(path, "ElementType", "missing (required)");
  spec.element = parseElementType(path, *type);
  if (const Entry* e = findAny(h, {"ElementNumberOfChannels"});
      e && io::parseInt(e->value, path, e->key) != 1)
    throw VolumeError(path, e->key, "only single-channel images are supported, got " + e->value);
  if (const Entry* e = findAny(h, {"ElementByteOrderMSB", "BinaryDataByteOrderMSB"}))
    spec.bigEndian = parseBool(path, *e);
  if (const Entry* e = findAny(h, {"BinaryData"}); e && !parseBool(path, *e))
    spec.encoding = io::Encoding::Ascii;
  if (const Entry* e = findAny(h, {"CompressedData"}); e && parseBool(path, *e)) {
    if (spec.encoding == io::Encoding::Ascii)
      throw VolumeError(path, e->key, "compressed text data is not supported");
    spec.encoding = io::Encoding::Zlib;
  }
  if (const Entry* e = findAny(h, {"CompressedDataSize"}); e && spec.encoding == io::Encoding::Zlib) {
    std::int64_t n = io::parseInt(e->value, path, e->key);
    if (n <= 0) throw VolumeError(path, e->key, "must be positive, got " + e->value);
    spec.compressedBytes = std::uint64_t(n);
  }
  if (const Entry* e = findAny(h, {"HeaderSize"})) {
    spec.byteSkip = io::parseInt(e->value, path, e->key);
    if (spec.byteSkip < -1) throw VolumeError(path, e->key, "must be -1 or more, got " + e->value);
  }

  const Entry& file = *findAny(h, {"ElementDataFile"});
  std::vector<std::string> words = io::splitWhitespace(file.value);
  if (words.empty()) throw VolumeError(path, file.key, "is empty");
  if (io::iequals(file.value, "LOCAL")) {
    spec.dataFile = path;
    spec.dataStart = h.dataStart;
  } else if (io::iequals(words[0], "LIST")) {
    throw VolumeError(path, file.key, "the LIST form (one file per slice) is not supported");
  } else if (words.size() >= 3 && words[0].find('%') != std::string::npos) {
    throw VolumeError(path, file.key, "the file-pattern form (one file per slice) is not supported");
  } else {
    std::filesystem::path p(file.value);
    spec.dataFile = p.is_absolute() ? p : path.parent_path() / p;
  }
  return spec;
}

}  // namespace

Volume loadMetaImage(const std::filesystem::path& path, const LoadOptions& options) {
  try {
    MetaHeader header = readHeader(path);
    io::FieldNames names;
    names.sizes = "DimSize";
    names.spacings = "ElementSpacing";
    names.directions = "TransformMatrix";
    names.origin = "Offset";
    names.byteSkip = "HeaderSize";
    names.dataFile = "ElementDataFile";
    names.compressedSize = "CompressedDataSize";
    names.type = "ElementType";
    names.encoding = "CompressedData";
    Grid grid = buildGrid(path, header, names);
    io::PayloadSpec spec = buildPayload(path, header, names);
    return io::readPayload(spec, grid, options);
  } catch (const VolumeError&) {
    throw;
  } catch (const std::exception& e) {
    throw VolumeError(path, "", e.what());
  }
}

}  // namespace tilecast
