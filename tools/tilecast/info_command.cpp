// `tilecast info`: what a volume is, and how its values are distributed.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <vector>

#include "cli_common.hpp"

namespace tilecast::cli {

namespace {

struct InfoOptions {
  InputOptions input;
  int bins = 16;
  bool quiet = false;
};

template <class T> std::vector<std::uint64_t> histogram(std::span<const T> v, ValueRange r, int bins, std::uint64_t& nonFinite) {
  std::vector<std::uint64_t> h(bins, 0);
  double scale = r.hi > r.lo ? bins / (r.hi - r.lo) : 0.0;
  for (T x : v) {
    double d = double(x);
    if (!std::isfinite(d)) { ++nonFinite; continue; }
    int b = std::clamp(int((d - r.lo) * scale), 0, bins - 1);
    ++h[b];
  }
  return h;
}

void run(const InfoOptions& o) {
  if (o.bins < 1 || o.bins > 256) throw UsageError("--bins: expected 1..256");
  Volume v = o.input.load(o.quiet);
  const Grid& g = v.grid();
  ValueRange r = v.range();
  std::printf("file:       %s\n", v.name.c_str());
  std::printf("dims:       %lld x %lld x %lld (%lld voxels)\n", (long long)g.dims[0], (long long)g.dims[1],
              (long long)g.dims[2], (long long)g.voxelCount());
  std::printf("type:       %s\n", std::string(toString(v.type())).c_str());
  std::printf("spacing:    %g %g %g mm\n", g.spacingMm.x, g.spacingMm.y, g.spacingMm.z);
  std::printf("origin:     %g %g %g mm\n", g.originMm.x, g.originMm.y, g.originMm.z);
  for (int j = 0; j < 3; ++j) {
    Vec3 c = g.direction.column(j);
    std::printf("%s %+.6f %+.6f %+.6f\n", j == 0 ? "direction: " : "           ", c.x, c.y, c.z);
  }
  std::printf("space:      %s\n", g.hasPatientSpace ? "patient (LPS)" : "none (image stack: slice 0 at the top)");
  Vec3 ext = hadamard(g.voxelBounds().extent(), g.spacingMm);
  std::printf("extent:     %g x %g x %g mm\n", ext.x, ext.y, ext.z);
  std::printf("range:      %g .. %g\n", r.lo, r.hi);
  std::uint64_t nonFinite = 0;
  std::vector<std::uint64_t> h;
  const Volume& cv = v;
  switch (v.type()) {
    case VoxelType::U8: h = histogram(cv.voxels<std::uint8_t>(), r, o.bins, nonFinite); break;
    case VoxelType::I16: h = histogram(cv.voxels<std::int16_t>(), r, o.bins, nonFinite); break;
    case VoxelType::U16: h = histogram(cv.voxels<std::uint16_t>(), r, o.bins, nonFinite); break;
    case VoxelType::F32: h = histogram(cv.voxels<float>(), r, o.bins, nonFinite); break;
  }
  if (nonFinite) std::printf("non-finite: %llu voxels (NaN or Inf)\n", (unsigned long long)nonFinite);
  std::uint64_t peak = *std::max_element(h.begin(), h.end());
  std::printf("histogram (log scale):\n");
  double width = (r.hi - r.lo) / o.bins;
  for (int b = 0; b < o.bins; ++b) {
    int bar = peak > 0 && h[b] > 0 ? int(std::round(40.0 * std::log1p(double(h[b])) / std::log1p(double(peak)))) : 0;
    std::printf("  %12.6g .. %-12.6g %12llu |%s\n", r.lo + b * width, r.lo + (b + 1) * width,
                (unsigned long long)h[b], std::string(std::size_t(bar), '#').c_str());
  }
}

}  // namespace

void addInfoCommand(CLI::App& app) {
  auto o = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand("info", "Describe a volume: grid, type, value range, histogram");
  o->input.addTo(*cmd);
  cmd->add_option("--bins", o->bins, "Histogram bins")->capture_default_str();
  cmd->add_flag("-q,--quiet", o->quiet, "No progress output");
  cmd->callback([o] { run(*o); });
}

}  // namespace tilecast::cli
