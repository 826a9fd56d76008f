// Empty tiles: classified conservatively, rendered as one fill each, and exact: a frame with fills
// is bit for bit the frame without them.
#include <catch2/catch.hpp>

#include <cstring>
#include <map>
#include <mutex>
#include <random>
#include <string>

#include "render/integrators.hpp"
#include "render/sampler.hpp"
#include "render_test_util.hpp"
#include "setup/empty_tiles.hpp"
#include "tilecast/engine.hpp"
#include "tilecast/schedule_sim.hpp"

using namespace tilecast;
using namespace tilecast::test;
using namespace tilecast::detail;

namespace {

std::shared_ptr<const Volume> phantom() {
  static const auto v = std::make_shared<const Volume>(makeSheppLogan(48));
  return v;
}

std::uint32_t bits(float x) {
  std::uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

bool samePixel(const PixelResult& a, const PixelResult& b) {
  return bits(a.r) == bits(b.r) && bits(a.g) == bits(b.g) && bits(a.b) == bits(b.b) && bits(a.a) == bits(b.a) &&
         bits(a.value) == bits(b.value);
}

TransferFunction bone(const Volume& v) { return presetTransferFunction("ct-bone", v.range(), guessHuOffset(v)); }

// What runFrame sets up for a frame.
FrameSetup setupFor(const Volume& v, const TransferFunction& tf, const Camera& camera, const RenderSettings& s,
                    ImageSize size) {
  const Scene scene = sceneOf(v, tf);
  RenderSettings r = resolveSettings(s, scene, size);
  const SamplingChoice sampling = chooseSampling(scene, r);
  r.stepMm = sampling.stepMm;
  r.ertAlpha = sampling.ertAlpha;
  return makeFrameSetup(scene, camera, r, size);
}

struct NamedCamera {
  const char* name;
  Camera camera;
};

// Zoomed out (many empty tiles), at an angle, orthographic, partly off-screen, close up, and
// from inside the volume.
std::vector<NamedCamera> cameras(const Volume& v) {
  const Grid& g = v.grid();
  const Vec3 centre = g.centreMm();
  const double r = g.radiusMm();
  Camera offScreen = Camera::orbit(g, 20, 10, 0.8);
  offScreen.lookAt = offScreen.lookAt + Vec3{0.9 * r, 0, 0.5 * r};  // the volume hangs off the corner
  Camera offScreenOrtho = offScreen;
  offScreenOrtho.projection = Projection::Orthographic;
  return {
      {"zoomed out", Camera::orbit(g, 0, 0, 0.35)},
      {"zoomed out at an angle", Camera::orbit(g, 37, 21, 0.5)},
      {"ortho at an angle", Camera::orbit(g, 120, -30, 0.5, Projection::Orthographic)},
      {"ortho, full view", Camera::orbit(g, 0, 0, 1.0, Projection::Orthographic)},
      {"partly off-screen", offScreen},
      {"ortho, partly off-screen", offScreenOrtho},
      {"close to a corner", Camera::lookAtCamera(centre + Vec3{1.05, 1.1, 1.0} * (r / std::sqrt(3.0)) * 1.02, centre,
                                                 {0, 0, 1})},
      {"inside", Camera::lookAtCamera(centre + Vec3{5, -3, 2}, centre + Vec3{0, 100, 0}, {0, 0, 1})},
  };
}

}  // namespace

TEST_CASE("the visible box holds every cell that is not transparent", "[engine][empty-tiles]") {
  auto v = phantom();
  RenderSettings s;
  const FrameSetup f = setupFor(*v, bone(*v), Camera::orbit(v->grid(), 0, 0), s, {32, 32});
  REQUIRE(f.empty.enabled());
  const Bounds3 box = visibleVoxelBox(f);
  // Smaller than the volume (the head does not fill its cube), yet it holds every sample position
  // whose cell is visible.
  CHECK(box.extent().x < f.voxelBox.extent().x);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> ux(float(f.voxelBox.lo.x), float(f.voxelBox.hi.x)),
      uy(float(f.voxelBox.lo.y), float(f.voxelBox.hi.y)), uz(float(f.voxelBox.lo.z), float(f.voxelBox.hi.z));
  int visible = 0;
  for (int n = 0; n < 200000; ++n) {
    const float x = ux(rng), y = uy(rng), z = uz(rng);
    if (f.empty.empty(f.empty.cellAt(x, y, z))) continue;
    ++visible;
    INFO(x << ", " << y << ", " << z);
    REQUIRE((x >= box.lo.x && x <= box.hi.x && y >= box.lo.y && y <= box.hi.y && z >= box.lo.z && z <= box.hi.z));
  }
  CHECK(visible > 0);
  // Other modes look at every cell.
  s.mode = BlendMode::Mip;
  const FrameSetup mip = setupFor(*v, bone(*v), Camera::orbit(v->grid(), 0, 0), s, {32, 32});
  CHECK(visibleVoxelBox(mip).lo == mip.voxelBox.lo);
  CHECK(visibleVoxelBox(mip).hi == mip.voxelBox.hi);
  // A transfer function that shows nothing leaves nothing to see: every tile is empty.
  s.mode = BlendMode::Composite;
  const FrameSetup none = setupFor(*v, test::constantTf({1, 1, 1}, 0), Camera::orbit(v->grid(), 0, 0), s, {32, 32});
  CHECK(!(visibleVoxelBox(none).lo.x <= visibleVoxelBox(none).hi.x));
  for (std::uint8_t e : findEmptyTiles(none, TileGrid(32, 32, 8))) CHECK(e == 1);
}

TEST_CASE("tiles marked empty hold no pixel whose ray meets anything visible", "[engine][empty-tiles]") {
  // Brute force: every pixel of every empty tile is traced as the renderer would trace it. Its ray
  // must miss the visible box (clipRay) and the renderer must agree: composite takes no sample
  // (all cells it crosses are transparent), other modes miss the volume. Every pixel of the tile
  // then equals the tile's first pixel, the fill.
  auto v = phantom();
  const Sampler<std::int16_t> sampler(*v);
  const ImageSize size{100, 75};  // 13 × 10 tiles of 8, partial at the right and bottom
  const int ts = 8;
  for (bool composite : {true, false})
    for (const NamedCamera& c : cameras(*v)) {
      RenderSettings s;
      s.mode = composite ? BlendMode::Composite : BlendMode::Mip;
      s.shade = false;
      const FrameSetup f = setupFor(*v, bone(*v), c.camera, s, size);
      const Bounds3 visible = visibleVoxelBox(f);
      const std::vector<std::uint8_t> empty = findEmptyTiles(f, TileGrid(size.width, size.height, ts));
      const int tilesX = (size.width + ts - 1) / ts;
      int emptyCount = 0;
      for (std::size_t t = 0; t < empty.size(); ++t) {
        if (!empty[t]) continue;
        ++emptyCount;
        const int x0 = int(t % std::size_t(tilesX)) * ts, y0 = int(t / std::size_t(tilesX)) * ts;
        auto trace = [&](int px, int py) {
          const Ray ray = pixelRay(f, px, py);
          return composite ? tracePixel<CompositeIntegrator<false>>(f, sampler, ray)
                           : tracePixel<ExtremumIntegrator<true>>(f, sampler, ray);
        };
        const PixelResult first = trace(x0, y0);
        for (int py = y0; py < std::min(y0 + ts, size.height); ++py)
          for (int px = x0; px < std::min(x0 + ts, size.width); ++px) {
            INFO(c.name << (composite ? " composite" : " mip") << ": pixel " << px << "," << py);
            const Ray ray = pixelRay(f, px, py);
            const Ray vray{f.voxelFromWorld * ray.origin + f.worldOriginInVoxel, f.voxelFromWorld * ray.dir};
            REQUIRE(clipRay(vray, visible, 0.0).empty());
            const PixelResult p = trace(px, py);
            REQUIRE(p.samples == 0);
            if (!composite) REQUIRE_FALSE(p.hit);
            REQUIRE(samePixel(p, first));
          }
      }
      INFO(c.name << (composite ? " composite" : " mip"));
      if (std::string(c.name) == "inside") CHECK(emptyCount == 0);
      if (std::string(c.name).starts_with("zoomed out")) CHECK(emptyCount > int(empty.size()) / 3);
    }
}

TEST_CASE("frames with fills equal frames without, bit for bit, in every mode", "[engine][empty-tiles][invariance]") {
  auto v = phantom();
  const ImageSize size{70, 45};  // partial edge tiles
  Engine engine(Scene::single(v), EngineOptions{2});
  struct Variant {
    BlendMode mode;
    bool preIntegrate;
    bool skip;
  };
  for (Variant m : {Variant{BlendMode::Composite, false, true}, Variant{BlendMode::Composite, true, true},
                    Variant{BlendMode::Composite, false, false}, Variant{BlendMode::Mip, false, true},
                    Variant{BlendMode::MinIp, false, true}, Variant{BlendMode::Average, false, true},
                    Variant{BlendMode::Xray, false, true}, Variant{BlendMode::Iso, false, true}})
    for (const NamedCamera& c : cameras(*v)) {
      FrameRequest r;
      r.camera = c.camera;
      r.scene = Scene::single(v, bone(*v));
      r.settings.mode = m.mode;
      r.settings.preIntegrate = m.preIntegrate;
      r.settings.skipEmptySpace = m.skip;
      r.settings.isoValue = 300;
      r.settings.background = {0.2, 0.3, 0.4};  // a miss shows it: the fill must too
      r.size = size;
      // Without fills, in one level: every pixel traced, the ground truth.
      FrameRequest plain = r;
      plain.refinement = Refinement::fromLevels(1);
      plain.emptyTiles = false;
      auto truth = std::make_shared<ImageAssembler>(size, plain.refinement, r.settings.background);
      engine.render(plain, truth).wait();
      const Image reference = truth->image();

      INFO(c.name << ", mode " << toString(m.mode) << (m.preIntegrate ? " pre-integrated" : "")
                  << (m.skip ? "" : " without skipping"));
      CHECK(bitEqual(render(r.scene, r.camera, r.settings, size), reference));
      for (Refinement ref : {Refinement::fromLevels(4), Refinement::fromTileSize(2)}) {
        r.refinement = ref;
        auto sink = std::make_shared<ImageAssembler>(size, ref, r.settings.background);
        RenderHandle h = engine.render(r, sink);
        h.wait();
        INFO("tile " << ref.tileSize);
        REQUIRE(bitEqual(sink->image(), reference));
        CHECK(h.progress() == 1.0);
        CHECK(h.stats().pixels == std::int64_t(size.width) * size.height);
        if (std::string(c.name) == "inside") CHECK(h.stats().emptyTiles == 0);
        if (std::string(c.name).starts_with("zoomed out")) CHECK(h.stats().emptyTiles > 0);
      }
    }
}

TEST_CASE("an empty tile costs one pixel and one delivery", "[engine][empty-tiles]") {
  // A sink that keeps what each tile received.
  struct Counting : TileSink {
    std::mutex mutex;
    std::map<std::pair<int, int>, std::vector<TileLevel>> tiles;
    void deliver(const TileLevel& t) override {
      std::lock_guard lock(mutex);
      TileLevel copy = t;
      copy.rgba = {};
      copy.value = {};
      tiles[{t.tileX, t.tileY}].push_back(copy);
    }
  };
  auto v = phantom();
  Engine engine(Scene::single(v), EngineOptions{2});
  const ImageSize size{96, 72};
  FrameRequest r;
  r.camera = Camera::orbit(v->grid(), 30, 10, 0.4);
  r.scene = Scene::single(v, bone(*v));
  r.size = size;
  r.refinement = Refinement::fromLevels(4);  // 8-pixel tiles: 12 × 9
  r.recordTrace = true;
  for (Scheduler sched : {Scheduler::FlowGraph, Scheduler::Queues, Scheduler::Levels}) {
    r.scheduler = sched;
    auto with = std::make_shared<Counting>();
    RenderHandle h = engine.render(r, with);
    h.wait();
    FrameRequest plain = r;
    plain.emptyTiles = false;
    RenderHandle p = engine.render(plain, std::make_shared<Counting>());
    p.wait();
    const FrameStats s = h.stats(), ps = p.stats();
    INFO("scheduler " << toString(sched));
    const int tiles = 12 * 9;
    REQUIRE(s.emptyTiles > tiles / 3);
    CHECK(ps.emptyTiles == 0);
    // The fills replace all the levels of their tiles, and nothing else changes.
    CHECK(s.tileLevels == (tiles - s.emptyTiles) * 4 + s.emptyTiles);
    CHECK(ps.tileLevels == tiles * 4);
    CHECK(s.samples <= ps.samples);
    CHECK(s.rays <= ps.rays);
    CHECK(s.pixels == ps.pixels);
    int fills = 0;
    for (const auto& [tile, levels] : with->tiles) {
      if (levels.front().fill) {
        ++fills;
        CHECK(levels.size() == 1u);
        CHECK(levels.front().level == 0);
        CHECK(levels.front().pixelCount == 1);
      } else {
        CHECK(levels.size() == 4u);
        for (const TileLevel& t : levels) CHECK_FALSE(t.fill);
      }
    }
    CHECK(fills == s.emptyTiles);
    CHECK(with->tiles.size() == std::size_t(tiles));
    int tracedFills = 0;
    for (const TaskRecord& t : s.trace) {
      if (!t.fill) continue;
      ++tracedFills;
      CHECK(t.level == 0);
      CHECK(t.pixels == std::min(8, size.width - t.tileX * 8) * std::min(8, size.height - t.tileY * 8));
    }
    CHECK(tracedFills == s.emptyTiles);
    // The simulator replays the frame: the filled tiles' finer levels are not tasks.
    CHECK(SimWorkload::fromTrace(s.trace).tasks() == s.tileLevels);
  }
}
