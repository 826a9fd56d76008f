// Packets of rays (render/packet.hpp): a ray traced in a packet, whatever rays share it, gives the
// pixel that tracing it alone gives, bit for bit.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "render/packet.hpp"
#include "setup/frame_setup.hpp"
#include "tilecast/phantom.hpp"
#include "tilecast/simd.hpp"
#include "tilecast/tilecast.hpp"

using namespace tilecast;
using namespace tilecast::detail;

namespace {

bool samePixel(const PixelResult& a, const PixelResult& b) {
  const float x[5] = {a.r, a.g, a.b, a.a, a.value}, y[5] = {b.r, b.g, b.b, b.a, b.value};
  return std::memcmp(x, y, sizeof x) == 0 && a.hit == b.hit;
}

// A float copy of a volume, with NaN voxels (missing data) scattered through it when `holes`.
Volume asFloat(const Volume& v, bool holes, std::uint32_t seed) {
  Volume out(v.grid(), VoxelType::F32);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pick(0, 199);
  const auto& d = v.grid().dims;
  for (std::int64_t k = 0; k < d[2]; ++k)
    for (std::int64_t j = 0; j < d[1]; ++j)
      for (std::int64_t i = 0; i < d[0]; ++i) out.setValue(i, j, k, holes && pick(rng) == 0 ? NAN : v.value(i, j, k));
  out.updateRange();
  return out;
}

template <bool Shade, class T>
void checkPackets(const FrameSetup& f, const Volume& volume, std::uint32_t seed, int& compared) {
  const Sampler<T> sampler(volume);
  if (!sampler.packetKernel()) return;  // the scalar target: no packets
  const PacketView view = packetView(f, sampler.kernelView());
  std::vector<Ray> rays;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) rays.push_back(pixelRay(f, x, y));
  std::vector<PixelResult> alone(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) alone[i] = tracePixel<CompositeIntegrator<Shade>>(f, sampler, rays[i]);
  // Packets of neighbours, of random rays from all over the image, and of every size.
  std::mt19937 rng(seed);
  std::vector<std::size_t> order(rays.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  for (int round = 0; round < 3; ++round) {
    if (round > 0) std::shuffle(order.begin(), order.end(), rng);
    std::size_t first = 0;
    while (first < order.size()) {
      const int n = int(std::min<std::size_t>(round == 2 ? std::size_t(1 + rng() % kPacketMax) : kPacketMax,
                                              order.size() - first));
      Ray packet[kPacketMax];
      PixelResult out[kPacketMax];
      for (int q = 0; q < n; ++q) packet[q] = rays[order[first + q]];
      tracePacket<Shade>(f, sampler, view, packet, n, out);
      for (int q = 0; q < n; ++q) {
        const std::size_t i = order[first + q];
        INFO("pixel " << i % std::size_t(f.width) << ", " << i / std::size_t(f.width) << ", round " << round);
        REQUIRE(samePixel(out[q], alone[i]));
        // Samples are counted in the cells that are not empty, up to where the ray ends.
        if (!alone[i].hit) CHECK(out[q].samples == 0);
        ++compared;
      }
      first += std::size_t(n);
    }
  }
}

}  // namespace

TEST_CASE("a ray traced in a packet gives the pixel it gives alone, whatever rays share the packet",
          "[engine][packet][skip]") {
  // 5 mm voxels: the steps below run from 1/16 of a voxel to 1.4 voxels.
  const Volume phantom = asFloat(makeSheppLogan(40), false, 3), holes = asFloat(makeSheppLogan(40), true, 3);
  int compared = 0, withVoxelCells = 0;
  for (const Volume* v : {&phantom, &holes}) {
    auto shared = std::make_shared<const Volume>(*v);
    for (const char* preset : {"ct-bone", "ct-glass"}) {
      const TransferFunction tf = presetTransferFunction(preset, v->range(), guessHuOffset(*v));
      const Scene scene = Scene::single(shared, tf);
      struct Variant {
        const char* what;
        double stepMm, ertAlpha;
        bool skip, cut;
        VoxelCellsWhen cells;
      };
      for (const Variant& k : {Variant{"defaults", 2.0, 0.99, true, false, VoxelCellsWhen::Now},
                               Variant{"no voxel cells", 2.0, 0.99, true, false, VoxelCellsWhen::IfKept},
                               Variant{"no skipping", 1.7, 0.99, false, false, VoxelCellsWhen::IfKept},
                               Variant{"no termination", 2.3, 1.0, true, false, VoxelCellsWhen::Now},
                               Variant{"tiny step, late termination", 0.31, 0.9999, true, false, VoxelCellsWhen::Now},
                               Variant{"coarse step", 7.1, 0.95, true, false, VoxelCellsWhen::Now},
                               Variant{"cropped and clipped", 2.0, 0.99, true, true, VoxelCellsWhen::Now}}) {
        for (const Camera& camera : {Camera::orbit(v->grid(), 31, 17, 1.2), Camera::orbit(v->grid(), 0, 0, 0.7),
                                     Camera::orbit(v->grid(), 90, 90, 1.0)}) {
          RenderSettings s;
          s.stepMm = k.stepMm;
          s.ertAlpha = k.ertAlpha;
          s.skipEmptySpace = k.skip;
          if (k.cut) {
            const Vec3 c = v->grid().centreMm();
            s.cropped = true;
            s.crop = {c - Vec3{15, 40, 12}, c + Vec3{40, 9, 40}};
            s.clipPlanes.push_back({normalize(Vec3{1, 2, -1}), dot(normalize(Vec3{1, 2, -1}), c) - 4});
          }
          for (bool shade : {true, false}) {
            s.shade = shade;
            const ImageSize size{29, 23};
            const RenderSettings resolved = resolveSettings(s, scene, size);
            const FrameSetup f = makeFrameSetup(scene, camera, resolved, size, k.cells);
            INFO(preset << ", " << k.what << ", shade " << shade << (v == &holes ? ", NaN voxels" : ""));
            withVoxelCells += f.voxelCells != nullptr;
            if (shade) checkPackets<true, float>(f, *v, 11, compared);
            else checkPackets<false, float>(f, *v, 11, compared);
          }
        }
      }
    }
  }
  if (compared == 0) WARN("this CPU or build has no SIMD target: no packets were traced");
  CHECK(withVoxelCells > 0);
}
