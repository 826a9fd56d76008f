// Progressive frames: the refinement pattern, bit-identity with one-shot renders, ordering,
// cancellation and the assembler's pixel replication.
#include <catch2/catch.hpp>

#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>
#include <set>
#include <tuple>

#include "render_test_util.hpp"
#include "tilecast/engine.hpp"
#include "tilecast/engine_tbb.hpp"

using namespace tilecast;
using namespace tilecast::test;

namespace {

std::shared_ptr<const Volume> phantom() {
  static const auto v = std::make_shared<const Volume>(makeSheppLogan(40));
  return v;
}

FrameRequest requestFor(const std::shared_ptr<const Volume>& v, ImageSize size, Refinement ref) {
  FrameRequest r;
  r.camera = Camera::orbit(v->grid(), 25, 15, 1.2);
  r.scene = Scene::single(v, presetTransferFunction("ct-bone", v->range(), guessHuOffset(*v)));
  r.size = size;
  r.refinement = ref;
  return r;
}

// Records what arrives, in order, from any thread.
class RecordingSink : public TileSink {
 public:
  void deliver(const TileLevel& t) override {
    std::lock_guard lock(mutex);
    arrivals.emplace_back(t.tileX, t.tileY, t.level, t.pixelCount, t.fill);
    pixels += t.fill ? t.width * t.height : t.pixelCount;  // a fill completes its whole tile
    cv.notify_all();
  }
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<std::tuple<int, int, int, int, bool>> arrivals;  // tile x, y, level, pixels, fill
  std::int64_t pixels = 0;
};

}  // namespace

TEST_CASE("the refinement pattern: 1, 3, 12, 48 pixels for an 8x8 tile in 4 levels", "[engine][progressive]") {
  Refinement r = Refinement::fromLevels(4);
  CHECK(r.tileSize == 8);
  std::vector<int> counts(4, 0);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      int levelsClaiming = 0;
      for (int k = 0; k < 4; ++k) levelsClaiming += r.isNew(x, y, k);
      REQUIRE(levelsClaiming == 1);  // every pixel is rendered exactly once
      ++counts[std::size_t(r.levelOf(x, y))];
    }
  CHECK(counts == std::vector<int>{1, 3, 12, 48});
  for (int k = 0; k < 4; ++k) CHECK(r.newPixels(8, 8, k) == counts[std::size_t(k)]);
  // Partial edge tiles: count lattice points inside a 5 × 3 corner of the tile.
  for (int k = 0; k < 4; ++k) {
    int n = 0;
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 5; ++x) n += r.isNew(x, y, k);
    CHECK(r.newPixels(5, 3, k) == n);
  }
  CHECK(Refinement::fromTileSize(16).levels == 5);
  CHECK(Refinement::fromLevels(1).tileSize == 16);
  CHECK_THROWS_AS(Refinement::fromTileSize(12), std::invalid_argument);
  CHECK_THROWS_AS(Refinement::fromLevels(9), std::invalid_argument);
  CHECK_THROWS_AS((Refinement{3, 6}.validate()), std::invalid_argument);
}

TEST_CASE("progressive equals one-shot, bit for bit, for every scheduler, tile, layout and thread count",
          "[engine][progressive][invariance]") {
  auto v = phantom();
  const ImageSize size{70, 45};  // not a multiple of any tile size: partial edge tiles
  FrameRequest base = requestFor(v, size, Refinement::fromLevels(1));
  RenderSettings one = base.settings;
  one.threads = 1;
  const Image reference = render(base.scene, base.camera, one, size);
  for (int threads : {1, 2, 3}) {
    Engine engine(Scene::single(v), EngineOptions{threads});
    for (Scheduler sched : {Scheduler::FlowGraph, Scheduler::Queues, Scheduler::Levels})
      for (int tile : {1, 2, 4, 8, 16, 32})
        for (auto [layout, block] : {std::pair{VoxelLayout::Linear, 0}, std::pair{VoxelLayout::Blocked, 5},
                                     std::pair{VoxelLayout::Blocked, 8}}) {
          FrameRequest r = base;
          r.refinement = Refinement::fromTileSize(tile);
          r.scheduler = sched;
          r.layout = layout;
          r.blockSize = block ? block : 8;
          auto sink = std::make_shared<ImageAssembler>(size, r.refinement);
          RenderHandle h = engine.render(r, sink);
          h.wait();
          INFO("threads " << threads << " scheduler " << int(sched) << " tile " << tile << " block " << block);
          REQUIRE_FALSE(h.stats().cancelled);
          REQUIRE(h.stats().pixels == std::int64_t(size.width) * size.height);
          REQUIRE(h.progress() == 1.0);
          REQUIRE(bitEqual(sink->image(), reference));
        }
  }
}

TEST_CASE("every mode is identical progressive and one-shot, and across layouts", "[engine][progressive][invariance]") {
  auto v = phantom();
  const ImageSize size{33, 29};
  Engine engine(Scene::single(v), EngineOptions{2});
  for (BlendMode mode : {BlendMode::Composite, BlendMode::Mip, BlendMode::MinIp, BlendMode::Average,
                         BlendMode::Xray, BlendMode::Iso}) {
    FrameRequest r = requestFor(v, size, Refinement::fromLevels(4));
    r.settings.mode = mode;
    r.settings.isoValue = 300;
    const Image reference = render(r.scene, r.camera, r.settings, size);
    for (VoxelLayout layout : {VoxelLayout::Linear, VoxelLayout::Blocked}) {
      r.layout = layout;
      auto sink = std::make_shared<ImageAssembler>(size, r.refinement);
      engine.render(r, sink).wait();
      INFO("mode " << int(mode) << " layout " << int(layout));
      REQUIRE(bitEqual(sink->image(), reference));
    }
  }
}

TEST_CASE("a tile's level k+1 never reaches the sink before its level k", "[engine][progressive]") {
  auto v = phantom();
  const ImageSize size{61, 47};
  Engine engine(Scene::single(v), EngineOptions{2});
  for (Scheduler sched : {Scheduler::FlowGraph, Scheduler::Queues, Scheduler::Levels}) {
    FrameRequest r = requestFor(v, size, Refinement::fromLevels(4));
    r.scheduler = sched;
    r.recordTrace = true;
    auto sink = std::make_shared<RecordingSink>();
    RenderHandle h = engine.render(r, sink);
    h.wait();
    std::map<std::pair<int, int>, int> next;
    for (auto [tx, ty, level, n, fill] : sink->arrivals) {
      INFO("scheduler " << int(sched) << " tile " << tx << "," << ty);
      REQUIRE(level == next[{tx, ty}]);
      // A fill is an empty tile's one delivery, standing for all of its levels.
      const int tw = std::min(8, size.width - tx * 8), th = std::min(8, size.height - ty * 8);
      REQUIRE(n == (fill ? 1 : r.refinement.newPixels(tw, th, level)));
      next[{tx, ty}] += fill ? 4 : 1;
    }
    CHECK(next.size() == 8u * 6u);
    for (auto& [tile, levels] : next) CHECK(levels == 4);
    CHECK(sink->pixels == std::int64_t(size.width) * size.height);
    // The trace lists the same tile-levels; its sequence numbers order each tile's levels.
    // (Concurrent deliveries of different tiles have no order between them.)
    FrameStats stats = h.stats();
    REQUIRE(stats.trace.size() == sink->arrivals.size());
    std::set<std::tuple<int, int, int>> traced, arrived;
    std::map<std::pair<int, int>, int> nextInTrace;
    for (const TaskRecord& t : stats.trace) {
      traced.emplace(t.tileX, t.tileY, t.level);
      CHECK(t.startMs <= t.endMs);
      CHECK(t.level == nextInTrace[{t.tileX, t.tileY}]++);
    }
    for (auto [tx, ty, level, n, fill] : sink->arrivals) arrived.emplace(tx, ty, level);
    CHECK(traced == arrived);
    CHECK(stats.level0Ms > 0);
    CHECK(stats.level0Ms <= stats.totalMs);
  }
}

TEST_CASE("a cancelled frame delivers nothing after cancel() returns", "[engine][progressive][cancel]") {
  auto v = std::make_shared<const Volume>(makeSheppLogan(96));
  Engine engine(Scene::single(v), EngineOptions{2});
  for (Scheduler sched : {Scheduler::FlowGraph, Scheduler::Queues, Scheduler::Levels}) {
    FrameRequest r = requestFor(v, {384, 384}, Refinement::fromLevels(4));
    r.scene.primary().transferFunction = presetTransferFunction("ct-glass", v->range(), guessHuOffset(*v));  // slow: no ERT
    r.scheduler = sched;
    auto sink = std::make_shared<RecordingSink>();
    RenderHandle h = engine.render(r, sink);
    {
      std::unique_lock lock(sink->mutex);
      sink->cv.wait(lock, [&] { return sink->arrivals.size() >= 3; });
    }
    h.cancel();
    std::size_t atCancel;
    {
      std::lock_guard lock(sink->mutex);
      atCancel = sink->arrivals.size();
    }
    h.wait();
    INFO("scheduler " << int(sched));
    CHECK(h.stats().cancelled);
    std::lock_guard lock(sink->mutex);
    CHECK(sink->arrivals.size() == atCancel);
    CHECK(sink->pixels < 384 * 384);
  }
}

TEST_CASE("a new request cancels the frame in flight; the newest completes", "[engine][progressive][cancel]") {
  auto v = std::make_shared<const Volume>(makeSheppLogan(96));
  Engine engine(Scene::single(v), EngineOptions{2});
  FrameRequest slow = requestFor(v, {384, 384}, Refinement::fromLevels(4));
  slow.scene.primary().transferFunction = presetTransferFunction("ct-glass", v->range(), guessHuOffset(*v));
  slow.epoch = 1;
  auto first = std::make_shared<RecordingSink>();
  RenderHandle a = engine.render(slow, first);
  {
    std::unique_lock lock(first->mutex);
    first->cv.wait(lock, [&] { return !first->arrivals.empty(); });
  }
  FrameRequest quick = requestFor(v, {64, 48}, Refinement::fromLevels(3));
  quick.epoch = 2;
  auto second = std::make_shared<ImageAssembler>(quick.size, quick.refinement);
  // Several requests in a burst: only the last must complete.
  FrameRequest dropped = quick;
  dropped.epoch = 3;
  RenderHandle c = engine.render(dropped, std::make_shared<RecordingSink>());
  std::size_t atSupersede;
  {
    std::lock_guard lock(first->mutex);
    atSupersede = first->arrivals.size();
  }
  quick.epoch = 4;
  RenderHandle b = engine.render(quick, second);
  b.wait();
  a.wait();
  c.wait();
  CHECK(a.stats().cancelled);
  CHECK(c.stats().cancelled);
  CHECK_FALSE(b.stats().cancelled);
  CHECK(b.stats().epoch == 4);
  {
    std::lock_guard lock(first->mutex);
    CHECK(first->arrivals.size() == atSupersede);
  }
  const Image reference = render(quick.scene, quick.camera, quick.settings, quick.size);
  CHECK(bitEqual(second->image(), reference));
}

TEST_CASE("a sink may cancel its own frame from inside deliver()", "[engine][progressive][cancel]") {
  struct SelfCancelling : TileSink {
    RenderHandle handle;
    std::mutex mutex;
    int count = 0;
    void deliver(const TileLevel&) override {
      std::lock_guard lock(mutex);
      if (++count == 5) handle.cancel();
    }
  };
  auto v = phantom();
  Engine engine(Scene::single(v), EngineOptions{2});
  auto sink = std::make_shared<SelfCancelling>();
  FrameRequest r = requestFor(v, {128, 128}, Refinement::fromLevels(4));
  std::unique_lock lock(sink->mutex);  // hold deliveries until the handle is stored
  sink->handle = engine.render(r, sink);
  lock.unlock();
  sink->handle.wait();
  CHECK(sink->handle.stats().cancelled);
  std::lock_guard again(sink->mutex);
  CHECK(sink->count >= 5);
  CHECK(sink->count < 5 + 2 * engine.concurrency());  // at most the ones already delivering
}

TEST_CASE("the engine lets go of a frame's sink once the frame is done", "[engine][progressive]") {
  // A handle outlives its frame (a server keeps the last one), and a sink may hold its own
  // frame's handle: neither may keep the sink alive after wait().
  auto v = phantom();
  Engine engine(Scene::single(v), EngineOptions{2});
  FrameRequest r = requestFor(v, {40, 30}, Refinement::fromLevels(3));
  auto first = std::make_shared<ImageAssembler>(r.size, r.refinement);
  auto second = std::make_shared<ImageAssembler>(r.size, r.refinement);
  std::weak_ptr<ImageAssembler> firstSink = first, secondSink = second;
  RenderHandle a = engine.render(r, std::move(first));
  RenderHandle b = engine.render(r, std::move(second));  // a is done, running or not yet started
  a.wait();
  b.wait();
  CHECK(firstSink.expired());
  CHECK(secondSink.expired());
}

TEST_CASE("an engine runs in a service's own arena", "[engine][progressive]") {
  tbb::task_arena arena(2);
  auto v = phantom();
  auto engine = makeEngine(Scene::single(v), arena);
  CHECK(engine->concurrency() == 2);
  FrameRequest r = requestFor(v, {40, 30}, Refinement::fromLevels(3));
  auto sink = std::make_shared<ImageAssembler>(r.size, r.refinement);
  engine->render(r, sink).wait();
  CHECK(bitEqual(sink->image(), render(r.scene, r.camera, r.settings, r.size)));
}

TEST_CASE("the assembler fills missing pixels from the nearest coarser pixel", "[engine][progressive]") {
  const Refinement ref = Refinement::fromLevels(3);  // 4 × 4 tiles
  ImageAssembler a({6, 4}, ref, {0.5, 0.5, 0.5});
  auto levelOf = [&](int tileX, int level, std::vector<float> colours) {
    TileLevel t;
    t.tileX = tileX;
    t.x0 = tileX * 4;
    t.width = tileX == 0 ? 4 : 2;
    t.height = 4;
    t.level = level;
    t.refinement = ref;
    std::vector<float> rgba, value;
    for (float c : colours) {
      rgba.insert(rgba.end(), {c, c, c, 1});
      value.push_back(c);
    }
    t.rgba = rgba;
    t.value = value;
    t.pixelCount = int(colours.size());
    a.deliver(t);
  };
  levelOf(0, 0, {0.1f});
  Image img = a.image();
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) CHECK(img.pixel(x, y)[0] == 0.1f);
  CHECK(img.pixel(5, 0)[0] == 0.5f);  // tile 1 has nothing yet: background
  CHECK(a.bestLevel(1, 0) == -1);
  // Level 1 of tile 0: pixels (2,0), (0,2), (2,2) in row-major order.
  levelOf(0, 1, {0.2f, 0.3f, 0.4f});
  img = a.image();
  CHECK(img.pixel(1, 1)[0] == 0.1f);
  CHECK(img.pixel(3, 1)[0] == 0.2f);
  CHECK(img.pixel(1, 3)[0] == 0.3f);
  CHECK(img.pixel(3, 3)[0] == 0.4f);
  CHECK(img.valueAt(3, 3) == 0.4f);
  CHECK(a.bestLevel(0, 0) == 1);
  // The partial tile (2 × 4 pixels): level 0 is its top-left pixel only.
  levelOf(1, 0, {0.9f});
  img = a.image();
  CHECK(img.pixel(5, 3)[0] == 0.9f);
  CHECK(a.pixelsReceived() == 5);
  TileLevel bad;
  bad.tileX = 7;
  bad.refinement = ref;
  CHECK_THROWS_AS(a.deliver(bad), std::invalid_argument);
}

TEST_CASE("the assembler fills a whole tile from a fill and counts it complete", "[engine][progressive]") {
  const Refinement ref = Refinement::fromLevels(3);  // 4 × 4 tiles
  ImageAssembler a({6, 4}, ref, {0.5, 0.5, 0.5});
  const std::vector<float> rgba = {0.25f, 0.5f, 0.75f, 0.f}, value = {1.f};
  TileLevel t;
  t.tileX = 1;  // the partial tile, 2 × 4 pixels
  t.x0 = 4;
  t.width = 2;
  t.height = 4;
  t.refinement = ref;
  t.rgba = rgba;
  t.value = value;
  t.pixelCount = 1;
  t.fill = true;
  a.deliver(t);
  CHECK(a.bestLevel(1, 0) == ref.levels - 1);
  CHECK(a.bestLevel(0, 0) == -1);
  CHECK(a.pixelsReceived() == 8);
  const Image img = a.image();
  for (int y = 0; y < 4; ++y)
    for (int x = 4; x < 6; ++x) {
      CHECK(std::equal(rgba.begin(), rgba.end(), img.pixel(x, y)));
      CHECK(img.valueAt(x, y) == 1.f);
    }
  CHECK(img.pixel(3, 3)[0] == 0.5f);  // the other tile is untouched
  TileLevel twoPixels = t;
  twoPixels.pixelCount = 2;
  CHECK_THROWS_AS(a.deliver(twoPixels), std::invalid_argument);
  TileLevel finer = t;
  finer.level = 1;
  CHECK_THROWS_AS(a.deliver(finer), std::invalid_argument);
}
