#include "tilecast/renderer.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "raycast.hpp"

namespace tilecast {

namespace detail {
namespace {

void validate(const RenderSettings& s, ImageSize size) {
  if (size.width <= 0 || size.height <= 0) throw std::invalid_argument("render: image size must be positive");
  if (std::int64_t(size.width) * size.height > (std::int64_t(1) << 28))
    throw std::invalid_argument("render: image larger than 2^28 pixels");
  if (!(s.stepMm >= 0) || !std::isfinite(s.stepMm)) throw std::invalid_argument("render: step must be positive");
  if (!(s.ertAlpha > 0 && s.ertAlpha <= 1)) throw std::invalid_argument("render: early termination alpha must be in (0, 1]");
  if (s.tileSize <= 0) throw std::invalid_argument("render: tile size must be positive");
  if (s.threads < 0) throw std::invalid_argument("render: thread count must not be negative");
  if (!std::isfinite(s.isoValue)) throw std::invalid_argument("render: iso value must be finite");
  if (!(s.muPerMm >= 0) || !std::isfinite(s.muPerMm)) throw std::invalid_argument("render: mu must be a non-negative number");
}

FrameSetup makeSetup(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                     const RenderSettings& s, ImageSize size) {
  const Grid& grid = volume.grid();
  FrameSetup f;
  f.width = size.width;
  f.height = size.height;
  f.eye = camera.eye;
  f.forward = normalize(camera.lookAt - camera.eye);
  Vec3 right = normalize(cross(f.forward, camera.up));
  Vec3 up = cross(right, f.forward);
  if (!(length(right) > 0)) throw std::invalid_argument("render: camera up vector is parallel to the view");
  double aspect = double(size.width) / size.height;
  f.ortho = camera.projection == Projection::Orthographic;
  double halfH = f.ortho ? camera.orthoHeightMm / 2 : std::tan(camera.fovYDeg * std::numbers::pi / 360);
  f.right = right * (halfH * aspect);
  f.up = up * halfH;

  f.voxelFromWorld = grid.worldFromVoxelLinear().inverse();
  f.worldOriginInVoxel = f.voxelFromWorld * (Vec3{} - grid.originMm);
  f.voxelBox = grid.voxelBounds();
  Mat3 g = grid.direction * Mat3::diagonal({1 / grid.spacingMm.x, 1 / grid.spacingMm.y, 1 / grid.spacingMm.z});
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) f.worldGradientFromVoxel.m[i][j] = float(g.m[i][j]);

  double step = s.stepMm > 0 ? s.stepMm : 0.5 * minComponent(grid.spacingMm);
  f.stepMm = float(step);
  f.ertTransmission = float(1.0 - s.ertAlpha);
  f.lighting = s.lighting;
  f.background = s.background;
  f.mode = s.mode;
  f.shade = s.shade;

  ValueRange range = volume.range();
  if (s.mode == BlendMode::Composite && (tf.colourPoints().empty() || tf.opacityPoints().empty()))
    throw std::invalid_argument("render: composite mode needs a transfer function");
  if (s.mode == BlendMode::Composite) f.table = TfTable(tf, range, step);
  ValueRange w = s.window.hi > s.window.lo ? s.window : range;
  f.windowLo = float(w.lo);
  f.windowScale = w.hi > w.lo ? float(1.0 / (w.hi - w.lo)) : 0.f;
  f.muZero = std::isnan(s.muZeroValue) ? range.lo : s.muZeroValue;
  f.muPerUnit = range.hi > f.muZero ? s.muPerMm / (range.hi - f.muZero) : 0.0;
  f.isoValue = float(s.isoValue);
  Vec3 ic = tf.colourPoints().empty() ? Vec3{1, 1, 1} : tf.colour(s.isoValue);
  f.isoColour = {float(ic.x), float(ic.y), float(ic.z)};
  return f;
}

struct Counters {
  std::atomic<std::uint64_t> rays{0}, samples{0};
};

template <class T, BlendMode M, bool Shade>
void renderTile(const FrameSetup& f, const Sampler<T>& sampler, int x0, int y0, int x1, int y1, Image& image,
                Counters& counters) {
  std::uint64_t rays = 0, samples = 0;
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      PixelResult p = tracePixel<T, M, Shade>(f, sampler, pixelRay(f, x, y));
      float tr = 1.f - p.a;
      float* px = image.pixel(x, y);
      px[0] = p.r + tr * float(f.background.x);
      px[1] = p.g + tr * float(f.background.y);
      px[2] = p.b + tr * float(f.background.z);
      px[3] = p.a;
      image.valueAt(x, y) = p.value;
      rays += p.hit;
      samples += p.samples;
    }
  }
  counters.rays.fetch_add(rays, std::memory_order_relaxed);
  counters.samples.fetch_add(samples, std::memory_order_relaxed);
}

using TileFn = void (*)(const FrameSetup&, const void*, int, int, int, int, Image&, Counters&);

template <class T, BlendMode M, bool Shade>
void renderTileErased(const FrameSetup& f, const void* sampler, int x0, int y0, int x1, int y1, Image& image,
                      Counters& c) {
  renderTile<T, M, Shade>(f, *static_cast<const Sampler<T>*>(sampler), x0, y0, x1, y1, image, c);
}

template <class T> TileFn pickTileFn(BlendMode mode, bool shade) {
  switch (mode) {
    case BlendMode::Composite:
      return shade ? &renderTileErased<T, BlendMode::Composite, true> : &renderTileErased<T, BlendMode::Composite, false>;
    case BlendMode::Mip: return &renderTileErased<T, BlendMode::Mip, false>;
    case BlendMode::MinIp: return &renderTileErased<T, BlendMode::MinIp, false>;
    case BlendMode::Average: return &renderTileErased<T, BlendMode::Average, false>;
    case BlendMode::Xray: return &renderTileErased<T, BlendMode::Xray, false>;
    case BlendMode::Iso:
      return shade ? &renderTileErased<T, BlendMode::Iso, true> : &renderTileErased<T, BlendMode::Iso, false>;
  }
  return nullptr;
}

template <class T>
void renderAll(const FrameSetup& f, const Volume& volume, const RenderSettings& s, Image& image, Counters& counters,
               int threads) {
  Sampler<T> sampler(volume);
  TileFn fn = pickTileFn<T>(s.mode, s.shade);
  const int ts = s.tileSize;
  const int tilesX = (f.width + ts - 1) / ts, tilesY = (f.height + ts - 1) / ts;
  // More threads than cores is allowed (thread-count sweeps need it); TBB caps its workers at
  // the core count unless told otherwise.
  std::optional<tbb::global_control> allow;
  if (threads > tbb::info::default_concurrency())
    allow.emplace(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, tilesX * tilesY, 1),
                      [&](const tbb::blocked_range<int>& r) {
                        for (int t = r.begin(); t < r.end(); ++t) {
                          int x0 = (t % tilesX) * ts, y0 = (t / tilesX) * ts;
                          fn(f, &sampler, x0, y0, std::min(x0 + ts, f.width), std::min(y0 + ts, f.height), image,
                             counters);
                        }
                      },
                      tbb::simple_partitioner());
  });
}

}  // namespace
}  // namespace detail

Image render(const Volume& volume, const TransferFunction& tf, const Camera& camera, const RenderSettings& settings,
             ImageSize size, RenderStats* stats) {
  using namespace detail;
  if (volume.empty()) throw std::invalid_argument("render: the volume is empty");
  validate(settings, size);
  auto start = std::chrono::steady_clock::now();
  FrameSetup f = makeSetup(volume, tf, camera, settings, size);
  Image image(size.width, size.height);
  Counters counters;
  int threads = settings.threads > 0 ? settings.threads : tbb::this_task_arena::max_concurrency();
  switch (volume.type()) {
    case VoxelType::U8: renderAll<std::uint8_t>(f, volume, settings, image, counters, threads); break;
    case VoxelType::I16: renderAll<std::int16_t>(f, volume, settings, image, counters, threads); break;
    case VoxelType::U16: renderAll<std::uint16_t>(f, volume, settings, image, counters, threads); break;
    case VoxelType::F32: renderAll<float>(f, volume, settings, image, counters, threads); break;
  }
  if (stats) {
    stats->renderMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    stats->rays = counters.rays.load();
    stats->samples = counters.samples.load();
    stats->threads = threads;
    stats->width = size.width;
    stats->height = size.height;
  }
  return image;
}

}  // namespace tilecast
