// NRRD (teem's "nearly raw raster data"): attached .nrrd and detached .nhdr headers.
// Format reference: http://teem.sourceforge.net/nrrd/format.html
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "io/io_util.hpp"

namespace tilecast {

namespace {

using io::parseInt;
using Vector = std::vector<double>;

constexpr std::size_t kMaxHeaderBytes = std::size_t{1} << 20;

struct RawHeader {
  std::map<std::string, std::string> fields;  // canonical name -> value
  std::uint64_t dataStart = 0;
  bool hasAttachedData = false;
};

// How a named space maps to LPS, the world frame of the engine.
struct SpaceInfo {
  int dimension = 3;
  bool patient = false;
  bool flipX = false, flipY = false;
};

std::string canonicalField(const std::string& name) {
  if (name == "datafile") return "data file";
  if (name == "byteskip") return "byte skip";
  if (name == "lineskip") return "line skip";
  if (name == "centerings") return "centers";
  return name;
}

RawHeader readHeader(const std::filesystem::path& path) {
  std::string text = io::readPrefix(path, kMaxHeaderBytes);
  std::size_t eol = text.find('\n');
  std::string magic(io::trim(text.substr(0, std::min<std::size_t>(eol, 64))));
  if (magic.size() != 8 || magic.compare(0, 7, "NRRD000") != 0 || magic[7] < '1' || magic[7] > '5')
    throw VolumeError(path, "magic", "not a NRRD file: the first line must be NRRD0001 … NRRD0005");
  RawHeader header;
  std::size_t pos = eol == std::string::npos ? text.size() : eol + 1;
  for (int lineNo = 2; pos < text.size(); ++lineNo) {
    eol = text.find('\n', pos);
    if (eol == std::string::npos && text.size() == kMaxHeaderBytes)
      throw VolumeError(path, "", "header longer than 1 MiB, or binary data without a blank line before it");
    std::size_t next = eol == std::string::npos ? text.size() : eol + 1;
    std::string_view line = io::trim(std::string_view(text).substr(pos, next - pos));
    pos = next;
    if (line.empty()) {
      header.dataStart = pos;
      header.hasAttachedData = true;
      break;
    }
    if (line.front() == '#') continue;
    std::size_t colon = line.find(':');
    if (colon == std::string_view::npos)
      throw VolumeError(
          path, "", "line " + std::to_string(lineNo) + " is not 'field: value': '" + std::string(line) + "'");
    if (colon + 1 < line.size() && line[colon + 1] == '=') continue;  // key:=value pairs carry no geometry
    std::string name = canonicalField(io::toLower(io::trim(line.substr(0, colon))));
    std::string value(io::trim(line.substr(colon + 1)));
    if (!header.fields.emplace(name, value).second) throw VolumeError(path, name, "given twice");
    // The lines after "data file: LIST" are file names, not fields.
    if (name == "data file" && value.compare(0, 4, "LIST") == 0) break;
  }
  return header;
}

io::ElementType parseType(const std::filesystem::path& path, const std::string& value) {
  std::string t;
  for (const std::string& word : io::splitWhitespace(io::toLower(value))) t += (t.empty() ? "" : " ") + word;
  static const std::map<std::string, io::ElementType> kTypes = [] {
    using E = io::ElementType;
    std::map<std::string, E> m;
    auto add = [&](E e, std::initializer_list<const char*> names) {
      for (const char* n : names) m[n] = e;
    };
    add(E::I8, {"signed char", "int8", "int8_t"});
    add(E::U8, {"uchar", "unsigned char", "uint8", "uint8_t"});
    add(E::I16, {"short", "short int", "signed short", "signed short int", "int16", "int16_t"});
    add(E::U16, {"ushort", "unsigned short", "unsigned short int", "uint16", "uint16_t"});
    add(E::I32, {"int", "signed int", "int32", "int32_t"});
    add(E::U32, {"uint", "unsigned int", "uint32", "uint32_t"});
    add(E::I64, {"longlong", "long long", "long long int", "signed long long", "signed long long int",
                 "int64", "int64_t"});
    add(E::U64, {"ulonglong", "unsigned long long", "unsigned long long int", "uint64", "uint64_t"});
    add(E::F32, {"float"});
    add(E::F64, {"double"});
    return m;
  }();
  auto it = kTypes.find(t);
  if (it != kTypes.end()) return it->second;
  throw VolumeError(path, "type",
                    "unknown or unsupported type '" + value + "' (scalar integer and float types only)");
}

io::Encoding parseEncoding(const std::filesystem::path& path, const std::string& value) {
  std::string e = io::toLower(value);
  if (e == "raw") return io::Encoding::Raw;
  if (e == "gzip" || e == "gz") return io::Encoding::Zlib;
  if (e == "ascii" || e == "text" || e == "txt") return io::Encoding::Ascii;
  if (e == "bzip2" || e == "bz2")
    throw VolumeError(path, "encoding", "bzip2 is not supported; re-save the file with raw or gzip encoding");
  throw VolumeError(path, "encoding", "unknown encoding '" + value + "' (known: raw, gzip, ascii)");
}

SpaceInfo parseSpace(const std::filesystem::path& path, const std::string& value) {
  std::string s = io::toLower(value);
  bool time = s.size() > 5 && s.compare(s.size() - 5, 5, "-time") == 0;
  if (time) s.resize(s.size() - 5);
  if (s == "rast" || s == "last" || s == "lpst") {
    time = true;
    s.pop_back();
  }
  SpaceInfo info;
  info.dimension = time ? 4 : 3;
  if (s == "right-anterior-superior" || s == "ras")
    info = {info.dimension, true, true, true};
  else if (s == "left-anterior-superior" || s == "las")
    info = {info.dimension, true, false, true};
  else if (s == "left-posterior-superior" || s == "lps" || s == "scanner-xyz")
    info.patient = true;
  else if (s != "3d-right-handed" && s != "3d-left-handed")
    throw VolumeError(path, "space", "unknown space '" + value + "'");
  return info;
}

// "(1,0,0)" with `dimension` components.
Vector parseVector(const std::filesystem::path& path, const std::string& field, std::string_view text,
                   int dimension) {
  text = io::trim(text);
  if (text.size() < 2 || text.front() != '(' || text.back() != ')')
    throw VolumeError(path, field, "expected a vector like (1,0,0), got '" + std::string(text) + "'");
  Vector v;
  std::string_view inner = text.substr(1, text.size() - 2);
  for (std::size_t start = 0;;) {
    std::size_t comma = inner.find(',', start);
    v.push_back(io::parseDouble(inner.substr(start, comma - start), path, field));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (int(v.size()) != dimension)
    throw VolumeError(
        path, field,
        "vector '" + std::string(text) + "' must have " + std::to_string(dimension) + " components");
  return v;
}

// One entry per axis: a vector, or nothing for a non-spatial axis ("none").
std::vector<std::optional<Vector>> parseDirections(const std::filesystem::path& path,
                                                   const std::string& value, int axes, int spaceDim) {
  std::vector<std::optional<Vector>> out;
  std::string_view rest = io::trim(value);
  while (!rest.empty()) {
    if (rest.substr(0, 4) == "none") {
      out.emplace_back();
      rest = io::trim(rest.substr(4));
      continue;
    }
    std::size_t close = rest.find(')');
    if (rest.front() != '(' || close == std::string_view::npos)
      throw VolumeError(path, "space directions",
                        "expected '(x,y,z)' or 'none' per axis, got '" + value + "'");
    out.push_back(parseVector(path, "space directions", rest.substr(0, close + 1), spaceDim));
    rest = io::trim(rest.substr(close + 1));
  }
  if (int(out.size()) != axes)
    throw VolumeError(path, "space directions",
                      "expected " + std::to_string(axes) + " entries, got '" + value + "'");
  return out;
}

const std::string* find(const RawHeader& h, const char* name) {
  auto it = h.fields.find(name);
  return it == h.fields.end() ? nullptr : &it->second;
}

const std::string& require(const std::filesystem::path& path, const RawHeader& h, const char* name) {
  if (const std::string* v = find(h, name)) return *v;
  throw VolumeError(path, name, "missing (required)");
}

Vec3 toLps(const Vector& v, const SpaceInfo& space) {
  Vec3 r{v.size() > 0 ? v[0] : 0, v.size() > 1 ? v[1] : 0, v.size() > 2 ? v[2] : 0};
  if (space.flipX) r.x = -r.x;
  if (space.flipY) r.y = -r.y;
  return r;
}

// A unit vector orthogonal to the given axis columns, for the axes a 1D or 2D file lacks.
Vec3 completeAxis(const std::vector<Vec3>& columns) {
  if (columns.size() >= 2) return normalize(cross(columns[0], columns[1]));
  Vec3 a = columns.empty() ? Vec3{1, 0, 0} : columns[0];
  Vec3 helper = std::abs(a.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  return normalize(cross(a, helper));
}

Grid buildGrid(const std::filesystem::path& path, const RawHeader& h) {
  std::int64_t dimension = parseInt(require(path, h, "dimension"), path, "dimension");
  if (dimension < 1 || dimension > 16)
    throw VolumeError(path, "dimension", std::to_string(dimension) + " is out of range 1..16");
  int dim = int(dimension);
  const std::string& sizeText = require(path, h, "sizes");
  std::vector<std::int64_t> sizes = io::parseInts(sizeText, std::size_t(dim), path, "sizes");
  for (std::int64_t s : sizes)
    if (s <= 0) throw VolumeError(path, "sizes", "expected positive integers, got '" + sizeText + "'");

  SpaceInfo space;
  bool hasSpace = find(h, "space") != nullptr;
  if (hasSpace) space = parseSpace(path, *find(h, "space"));
  if (const std::string* sd = find(h, "space dimension")) {
    if (hasSpace) throw VolumeError(path, "space dimension", "cannot be given together with 'space'");
    std::int64_t n = parseInt(*sd, path, "space dimension");
    if (n < 1 || n > 16) throw VolumeError(path, "space dimension", "must be 1..16");
    space.dimension = int(n);
    hasSpace = true;
  }
  std::vector<std::optional<Vector>> directions;
  if (const std::string* v = find(h, "space directions")) {
    if (!hasSpace) throw VolumeError(path, "space directions", "needs a 'space' or 'space dimension' field");
    directions = parseDirections(path, *v, dim, space.dimension);
  }
  std::vector<double> spacings;
  if (const std::string* v = find(h, "spacings")) {
    std::vector<std::string> tokens = io::splitWhitespace(*v);
    if (int(tokens.size()) != dim)
      throw VolumeError(path, "spacings", "expected " + std::to_string(dim) + " numbers, got '" + *v + "'");
    for (const std::string& t : tokens) spacings.push_back(io::parseDouble(t, path, "spacings"));
  }

  // Keep at most three axes: size-1 axes can go, non-spatial ones first, then trailing ones.
  std::vector<int> axes;
  for (int a = 0; a < dim; ++a)
    if (!(sizes[a] == 1 && !directions.empty() && !directions[a])) axes.push_back(a);
  for (int a = int(axes.size()) - 1; a >= 0 && axes.size() > 3; --a)
    if (sizes[axes[a]] == 1) axes.erase(axes.begin() + a);
  if (axes.size() > 3)
    throw VolumeError(
        path, "sizes",
        "'" + sizeText + "' has more than three axes longer than 1; only scalar 3D volumes are supported");

  Grid grid;
  std::vector<Vec3> columns;
  for (int n = 0; n < int(axes.size()); ++n) {
    int a = axes[n];
    grid.dims[n] = sizes[a];
    if (!directions.empty()) {
      if (!directions[a])
        throw VolumeError(
            path, "space directions",
            "axis " + std::to_string(a) + " is not spatial ('none'); multi-component data is not supported");
      Vec3 v = toLps(*directions[a], space);
      if (!(length(v) > 0) || !std::isfinite(length(v)))
        throw VolumeError(path, "space directions",
                          "axis " + std::to_string(a) + " has a zero or non-finite vector");
      grid.spacingMm[n] = length(v);
      columns.push_back(v / length(v));
    } else {
      grid.spacingMm[n] = spacings.empty() ? 1.0 : spacings[a];
      Vec3 unit;
      unit[n] = 1;
      columns.push_back(toLps({unit.x, unit.y, unit.z}, space));
    }
  }
  for (int n = int(axes.size()); n < 3; ++n) {
    grid.dims[n] = 1;
    columns.push_back(completeAxis(columns));
  }
  grid.direction = Mat3::fromColumns(columns[0], columns[1], columns[2]);
  if (const std::string* v = find(h, "space origin")) {
    if (!hasSpace) throw VolumeError(path, "space origin", "needs a 'space' or 'space dimension' field");
    grid.originMm = toLps(parseVector(path, "space origin", *v, space.dimension), space);
  }
  grid.hasPatientSpace = space.patient;
  return grid;
}

io::PayloadSpec buildPayload(const std::filesystem::path& path, const RawHeader& h) {
  io::PayloadSpec spec;
  spec.headerFile = path;
  spec.element = parseType(path, require(path, h, "type"));
  spec.encoding = parseEncoding(path, require(path, h, "encoding"));
  spec.skipDecoded = true;  // NRRD's byte skip counts decompressed bytes
  if (const std::string* e = find(h, "endian")) {
    std::string v = io::toLower(*e);
    if (v != "little" && v != "big")
      throw VolumeError(path, "endian", "must be 'little' or 'big', got '" + *e + "'");
    spec.bigEndian = v == "big";
  } else if (io::elementBytes(spec.element) > 1 && spec.encoding != io::Encoding::Ascii) {
    throw VolumeError(path, "endian", "missing; required for multi-byte types");
  }
  if (const std::string* v = find(h, "byte skip")) {
    spec.byteSkip = parseInt(*v, path, "byte skip");
    if (spec.byteSkip < -1) throw VolumeError(path, "byte skip", "must be -1 or more, got " + *v);
    if (spec.byteSkip == -1 && spec.encoding != io::Encoding::Raw)
      throw VolumeError(path, "byte skip", "-1 is only allowed with raw encoding");
  }
  if (const std::string* v = find(h, "line skip")) {
    std::int64_t n = parseInt(*v, path, "line skip");
    if (n < 0) throw VolumeError(path, "line skip", "must not be negative, got " + *v);
    spec.lineSkip = std::uint64_t(n);
  }
  if (const std::string* v = find(h, "data file")) {
    std::vector<std::string> words = io::splitWhitespace(*v);
    if (!words.empty() && words[0] == "LIST")
      throw VolumeError(path, "data file", "the LIST form (one file per slice) is not supported");
    if (words.size() >= 4 && words[0].find('%') != std::string::npos)
      throw VolumeError(path, "data file", "the format-string form (one file per slice) is not supported");
    std::filesystem::path file(*v);
    spec.dataFile = file.is_absolute() ? file : path.parent_path() / file;
  } else if (h.hasAttachedData) {
    spec.dataFile = path;
    spec.dataStart = h.dataStart;
  } else {
    throw VolumeError(path, "data file", "missing, and no data follows the header");
  }
  return spec;
}

const char* nrrdTypeName(VoxelType type) {
  switch (type) {
    case VoxelType::U8: return "uint8";
    case VoxelType::I16: return "int16";
    case VoxelType::U16: return "uint16";
    case VoxelType::F32: return "float";
  }
  return "uint8";
}

std::string vectorText(Vec3 v) {
  // A stream rather than operator+ chains, which trip GCC 12's -Wrestrict false positive.
  std::ostringstream out;
  out << '(' << io::formatDouble(v.x) << ',' << io::formatDouble(v.y) << ',' << io::formatDouble(v.z) << ')';
  return out.str();
}

}  // namespace

Volume loadNrrd(const std::filesystem::path& path, const LoadOptions& options) {
  try {
    RawHeader header = readHeader(path);
    Grid grid = buildGrid(path, header);
    io::PayloadSpec spec = buildPayload(path, header);
    return io::readPayload(spec, grid, options);
  } catch (const VolumeError&) {
    throw;
  } catch (const std::exception& e) {
    throw VolumeError(path, "", e.what());
  }
}

void saveNrrd(const Volume& volume, const std::filesystem::path& path, const NrrdWriteOptions& options) {
  if (volume.empty()) throw VolumeError(path, "", "cannot save an empty volume");
  const Grid& g = volume.grid();
  bool gzip = options.encoding == NrrdEncoding::Gzip;
  bool placed = g.hasPatientSpace || !(g.direction == Mat3::identity()) || !(g.originMm == Vec3{});
  std::ostringstream h;
  h << "NRRD0005\n# written by Tilecast\n";
  h << "type: " << nrrdTypeName(volume.type()) << "\ndimension: 3\n";
  // A generic "space dimension" keeps an oriented grid that is not placed in patient space.
  if (g.hasPatientSpace)
    h << "space: left-posterior-superior\n";
  else if (placed)
    h << "space dimension: 3\n";
  h << "sizes: " << g.dims[0] << " " << g.dims[1] << " " << g.dims[2] << "\n";
  if (placed) {
    h << "space directions:";
    for (int a = 0; a < 3; ++a) h << " " << vectorText(g.direction.column(a) * g.spacingMm[a]);
    h << "\nspace origin: " << vectorText(g.originMm) << "\n";
  } else {
    h << "spacings: " << io::formatDouble(g.spacingMm.x) << " " << io::formatDouble(g.spacingMm.y) << " "
      << io::formatDouble(g.spacingMm.z) << "\n";
  }
  h << "endian: little\nencoding: " << (gzip ? "gzip" : "raw") << "\n";
  std::filesystem::path dataPath = path;
  if (options.detached) {
    dataPath = path.parent_path() / (path.stem().string() + (gzip ? ".raw.gz" : ".raw"));
    if (dataPath == path)
      throw VolumeError(path, "data file", "the header and the data would be the same file");
    h << "data file: " << dataPath.filename().string() << "\n";
  } else {
    h << "\n";
  }

  std::vector<std::byte> swapped;
  std::span<const std::byte> data = volume.bytes();
  if (io::hostIsBigEndian() && voxelBytes(volume.type()) > 1) {
    swapped.assign(data.begin(), data.end());
    io::swapBytes(swapped, voxelBytes(volume.type()));
    data = swapped;
  }
  std::ofstream header(path, std::ios::binary | std::ios::trunc);
  header << h.str();
  std::ofstream detachedData;
  if (options.detached) detachedData.open(dataPath, std::ios::binary | std::ios::trunc);
  std::ofstream& out = options.detached ? detachedData : header;
  bool ok = bool(header) && bool(out);
  if (ok && gzip)
    ok = io::writeGzip(out, data);
  else if (ok)
    ok = bool(out.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size())));
  out.flush();
  header.flush();
  if (!ok || !out || !header)
    throw VolumeError(options.detached && header ? dataPath : path, "",
                      "writing failed (disk full or no permission?)");
}

}  // namespace tilecast
