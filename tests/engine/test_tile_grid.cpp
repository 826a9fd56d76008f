// The tile lattice and the pixel walks that every producer and consumer of tile-levels shares.
#include <catch2/catch.hpp>

#include <set>
#include <utility>
#include <vector>

#include "tilecast/refinement.hpp"

using namespace tilecast;

TEST_CASE("a tile grid covers the image exactly once, with partial tiles at the right and bottom",
          "[engine][tile-grid]") {
  for (auto [w, h, ts] : {std::tuple{100, 75, 8}, {64, 64, 16}, {1, 1, 16}, {17, 33, 16}, {5, 3, 1}}) {
    const TileGrid grid(w, h, ts);
    CHECK(grid.tilesX() == (w + ts - 1) / ts);
    CHECK(grid.tilesY() == (h + ts - 1) / ts);
    std::vector<int> covered(std::size_t(w) * h, 0);
    for (int t = 0; t < grid.count(); ++t) {
      const TileRect r = grid.tile(t);
      CHECK(grid.indexOf(r.tileX, r.tileY) == t);
      CHECK(r.x0 == r.tileX * ts);
      CHECK(r.y0 == r.tileY * ts);
      CHECK(r.width >= 1);
      CHECK(r.width <= ts);
      for (int y = r.y0; y < r.y0 + r.height; ++y)
        for (int x = r.x0; x < r.x0 + r.width; ++x) ++covered[std::size_t(y) * w + x];
    }
    for (int c : covered) REQUIRE(c == 1);
    CHECK_FALSE(grid.contains(grid.tilesX(), 0));
    CHECK_FALSE(grid.contains(0, -1));
    CHECK(grid.contains(grid.tilesX() - 1, grid.tilesY() - 1));
  }
  CHECK_THROWS_AS(TileGrid(0, 4, 8), std::invalid_argument);
  CHECK_THROWS_AS(TileGrid(4, 4, 0), std::invalid_argument);
}

TEST_CASE("forEachNewPixel visits exactly the pixels isNew names, once each, row-major", "[engine][tile-grid]") {
  for (int levels : {1, 2, 3, 4, 5})
    for (auto [w, h] : {std::pair{16, 16}, {5, 3}, {16, 1}, {1, 9}, {11, 16}}) {
      const Refinement r = Refinement::fromLevels(levels);
      if (w > r.tileSize || h > r.tileSize) continue;
      std::set<std::pair<int, int>> seen;
      for (int level = 0; level < levels; ++level) {
        std::vector<std::pair<int, int>> order;
        forEachNewPixel(r, w, h, level, [&](int x, int y) { order.emplace_back(y, x); });
        CHECK(int(order.size()) == r.newPixels(w, h, level));
        CHECK(std::is_sorted(order.begin(), order.end()));  // row-major: by row, then column
        for (auto [y, x] : order) {
          REQUIRE(r.isNew(x, y, level));
          REQUIRE(seen.insert({x, y}).second);
        }
      }
      CHECK(int(seen.size()) == w * h);  // every pixel of the tile, once
    }
}

TEST_CASE("forEachNewRow stops when asked and says so", "[engine][tile-grid]") {
  const Refinement r = Refinement::fromLevels(4);
  int rows = 0;
  CHECK_FALSE(forEachNewRow(r, 8, 3, [&](int, int, int) { return ++rows < 2; }));
  CHECK(rows == 2);
  CHECK(forEachNewRow(r, 8, 3, [](int, int, int) { return true; }));
}

TEST_CASE("replication copies, for every missing pixel, the top-left lattice point of its cell",
          "[engine][tile-grid]") {
  const Refinement r = Refinement::fromLevels(4);
  for (int best = 0; best < 3; ++best) {
    int missing = 0;
    forEachReplicatedPixel(r, 7, 6, best, [&](int x, int y, int sx, int sy) {
      ++missing;
      REQUIRE(r.levelOf(x, y) > best);   // not rendered yet
      REQUIRE(r.levelOf(sx, sy) <= best);  // the source is
      REQUIRE(sx <= x);
      REQUIRE(sy <= y);
      REQUIRE(x - sx < r.stride(best));
      REQUIRE(y - sy < r.stride(best));
    });
    int rendered = 0;
    for (int k = 0; k <= best; ++k) rendered += r.newPixels(7, 6, k);
    CHECK(missing == 7 * 6 - rendered);
  }
}
