// `tilecast phantom` and `tilecast convert`: make and rewrite volume files.
#include <cstdio>
#include <limits>
#include <memory>

#include "cli_common.hpp"

namespace tilecast::cli {

namespace {

NrrdWriteOptions writeOptionsFor(const std::string& output, bool gzip) {
  auto ext = std::filesystem::path(output).extension().string();
  if (ext != ".nrrd" && ext != ".nhdr")
    throw UsageError("output: expected a .nrrd or .nhdr file name, got '" + output + "'");
  NrrdWriteOptions w;
  w.detached = ext == ".nhdr";
  w.encoding = gzip ? NrrdEncoding::Gzip : NrrdEncoding::Raw;
  return w;
}

double typeLowest(VoxelType t) {
  switch (t) {
    case VoxelType::U8: return 0;
    case VoxelType::I16: return std::numeric_limits<std::int16_t>::lowest();
    case VoxelType::U16: return 0;
    case VoxelType::F32: return std::numeric_limits<float>::lowest();
  }
  return 0;
}
double typeMax(VoxelType t) {
  switch (t) {
    case VoxelType::U8: return 255;
    case VoxelType::I16: return std::numeric_limits<std::int16_t>::max();
    case VoxelType::U16: return std::numeric_limits<std::uint16_t>::max();
    case VoxelType::F32: return std::numeric_limits<float>::max();
  }
  return 0;
}

// Converts to another voxel type, clamping to its range; with `rescale`, maps the value range
// linearly onto the whole range of the (integer) target type.
Volume convertType(const Volume& in, VoxelType type, bool rescale, Progress& progress) {
  Volume out(in.grid(), type);
  out.name = in.name;
  ValueRange r = in.range();
  double scale = 1, offset = 0;
  if (rescale && type != VoxelType::F32 && r.hi > r.lo) {
    scale = (typeMax(type) - typeLowest(type)) / (r.hi - r.lo);
    offset = typeLowest(type) - r.lo * scale;
  }
  const auto& d = in.grid().dims;
  for (std::int64_t k = 0; k < d[2]; ++k) {
    for (std::int64_t j = 0; j < d[1]; ++j)
      for (std::int64_t i = 0; i < d[0]; ++i) {
        double v = in.value(i, j, k);
        out.setValue(i, j, k, std::isfinite(v) ? v * scale + offset : v);
      }
    progress.update(double(k + 1) / double(d[2]));
  }
  out.updateRange();
  return out;
}

struct PhantomOptions {
  std::string name, output;
  int size = 128;
  bool gzip = false;
};

struct ConvertOptions {
  InputOptions input;
  std::string output, type;
  bool rescale = false, gzip = false, quiet = false;
};

void runPhantom(const PhantomOptions& o) {
  NrrdWriteOptions w = writeOptionsFor(o.output, o.gzip);
  Volume v;
  try {
    v = makePhantom(o.name, o.size);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  saveNrrd(v, o.output, w);
}

void runConvert(const ConvertOptions& o) {
  NrrdWriteOptions w = writeOptionsFor(o.output, o.gzip);
  Volume v = o.input.load(o.quiet);
  if (!o.type.empty()) {
    VoxelType t = parseVoxelType(o.type, "--type");
    if (t != v.type() || o.rescale) {
      Progress progress("converting", o.quiet);
      v = convertType(v, t, o.rescale, progress);
    }
  } else if (o.rescale) {
    throw UsageError("--rescale needs --type");
  }
  saveNrrd(v, o.output, w);
}

}  // namespace

void addVolumeCommands(CLI::App& app) {
  auto p = std::make_shared<PhantomOptions>();
  std::string names;
  for (const auto& n : phantomNames()) names += (names.empty() ? "" : ", ") + n;
  CLI::App* phantom = app.add_subcommand("phantom", "Write a built-in phantom volume as NRRD");
  phantom->add_option("NAME", p->name, "One of: " + names)->required();
  phantom->add_option("-o,--output", p->output, "Output .nrrd (attached) or .nhdr (detached)")->required();
  phantom->add_option("--size", p->size, "Voxels along each axis")->capture_default_str();
  phantom->add_flag("--gzip", p->gzip, "gzip-encode the voxels");
  phantom->callback([p] { runPhantom(*p); });

  auto c = std::make_shared<ConvertOptions>();
  CLI::App* convert = app.add_subcommand("convert", "Convert a volume to NRRD, optionally to another voxel type");
  c->input.addTo(*convert);
  convert->add_option("OUTPUT", c->output, "Output .nrrd (attached) or .nhdr (detached)")->required();
  convert->add_option("--type", c->type, "Voxel type of the output: u8, i16, u16, f32");
  convert->add_flag("--rescale", c->rescale, "Map the value range onto the whole range of --type");
  convert->add_flag("--gzip", c->gzip, "gzip-encode the voxels");
  convert->add_flag("-q,--quiet", c->quiet, "No progress output");
  convert->callback([c] { runConvert(*c); });
}

}  // namespace tilecast::cli
