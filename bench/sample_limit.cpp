// What this machine can do at best per ray-casting sample, for BENCHMARKS §9: the read bandwidth
// of one core, the throughput of 32-bit gathers, and the smallest useful sample loop (trilinear u8
// sampling, a 1D table lookup and front-to-back compositing along oblique rays through a
// 512×512×218 volume; no shading, skipping or termination), scalar and with Highway over packets
// of rays (16 a packet with AVX-512). Each figure is the median of --reps runs on one thread.
//
//   build/bench/tilecast_bench_limit [--reps 7]
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "sample_limit.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <cstdint>
#include <vector>

#ifndef TILECAST_BENCH_LIMIT_SCENE
#define TILECAST_BENCH_LIMIT_SCENE
namespace limit {

// The volume, the table and the rays every variant shares.
struct Scene {
  std::int32_t nx = 512, ny = 512, nz = 218;
  std::vector<std::uint8_t> voxels;
  std::vector<float> alpha, red, green, blue;  // 256 entries: opacity per step and colour
  int rays = 0, samples = 0;                   // samples per ray
  std::vector<float> ox, oy, oz;               // per ray, in voxels
  float dx = 0, dy = 0, dz = 0;                // one direction, one voxel long
};

}  // namespace limit
#endif

HWY_BEFORE_NAMESPACE();
namespace limit::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Rays [first, first + lanes·k): one per lane, all samples, no termination. Returns the sum of
// the pixels' alpha (so nothing is optimised away).
double PacketRays(const Scene& s) {
  const hn::ScalableTag<float> df;
  const hn::RebindToSigned<decltype(df)> di;
  const hn::RebindToUnsigned<decltype(df)> du;
  const int lanes = int(hn::Lanes(df));
  double total = 0;
  const auto* words = reinterpret_cast<const std::int32_t*>(s.voxels.data());
  const auto sy = hn::Set(di, s.nx), sz = hn::Set(di, s.nx * s.ny);
  const auto maxX = hn::Set(df, float(s.nx - 2)), maxY = hn::Set(df, float(s.ny - 2)), maxZ = hn::Set(df, float(s.nz - 2));
  auto pairAt = [&](decltype(hn::Zero(di)) at, decltype(hn::Zero(df))& a, decltype(hn::Zero(df))& b) HWY_ATTR {
    const auto from = hn::Max(hn::Sub(at, hn::Set(di, 2)), hn::Zero(di));
    const auto w = hn::Shr(hn::BitCast(du, hn::GatherOffset(di, words, from)), hn::BitCast(du, hn::ShiftLeft<3>(hn::Sub(at, from))));
    a = hn::ConvertTo(df, hn::BitCast(di, hn::And(w, hn::Set(du, 0xFF))));
    b = hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRight<8>(w), hn::Set(du, 0xFF))));
  };
  auto lerp = [](auto a, auto b, auto f) HWY_ATTR { return hn::Add(a, hn::Mul(f, hn::Sub(b, a))); };
  for (int r = 0; r + lanes <= s.rays; r += lanes) {
    auto x = hn::LoadU(df, s.ox.data() + r), y = hn::LoadU(df, s.oy.data() + r), z = hn::LoadU(df, s.oz.data() + r);
    auto tr = hn::Set(df, 1.f), cr = hn::Zero(df), cg = hn::Zero(df), cb = hn::Zero(df);
    for (int k = 0; k < s.samples; ++k) {
      const auto xc = hn::Min(hn::Max(x, hn::Zero(df)), maxX), yc = hn::Min(hn::Max(y, hn::Zero(df)), maxY),
                 zc = hn::Min(hn::Max(z, hn::Zero(df)), maxZ);
      const auto i = hn::ConvertTo(di, xc), j = hn::ConvertTo(di, yc), kk = hn::ConvertTo(di, zc);
      const auto fx = hn::Sub(xc, hn::ConvertTo(df, i)), fy = hn::Sub(yc, hn::ConvertTo(df, j)),
                 fz = hn::Sub(zc, hn::ConvertTo(df, kk));
      const auto at = hn::Add(i, hn::Add(hn::Mul(j, sy), hn::Mul(kk, sz)));
      decltype(hn::Zero(df)) c000, c100, c010, c110, c001, c101, c011, c111;
      pairAt(at, c000, c100);
      pairAt(hn::Add(at, sy), c010, c110);
      pairAt(hn::Add(at, sz), c001, c101);
      pairAt(hn::Add(at, hn::Add(sy, sz)), c011, c111);
      const auto v = lerp(lerp(lerp(c000, c100, fx), lerp(c010, c110, fx), fy),
                          lerp(lerp(c001, c101, fx), lerp(c011, c111, fx), fy), fz);
      const auto e = hn::ConvertTo(di, v);
      const auto a = hn::GatherIndex(df, s.alpha.data(), e);
      const auto w = hn::Mul(tr, a);
      cr = hn::Add(cr, hn::Mul(w, hn::GatherIndex(df, s.red.data(), e)));
      cg = hn::Add(cg, hn::Mul(w, hn::GatherIndex(df, s.green.data(), e)));
      cb = hn::Add(cb, hn::Mul(w, hn::GatherIndex(df, s.blue.data(), e)));
      tr = hn::Sub(tr, w);
      x = hn::Add(x, hn::Set(df, s.dx));
      y = hn::Add(y, hn::Set(df, s.dy));
      z = hn::Add(z, hn::Set(df, s.dz));
    }
    auto sum = [&](decltype(tr) v) HWY_ATTR { return double(hn::GetLane(hn::SumOfLanes(df, v))); };
    total += sum(hn::Sub(hn::Set(df, 1.f), tr)) + 1e-9 * (sum(cr) + sum(cg) + sum(cb));
  }
  return total;
}

// Gathers of 32-bit words at the indices given, summed: ns per lane for a working set of any size.
std::int64_t GatherSum(const std::int32_t* base, const std::int32_t* index, std::int64_t n) {
  const hn::ScalableTag<std::int32_t> di;
  auto acc = hn::Zero(di);
  for (std::int64_t i = 0; i + std::int64_t(hn::Lanes(di)) <= n; i += std::int64_t(hn::Lanes(di)))
    acc = hn::Add(acc, hn::GatherIndex(di, base, hn::LoadU(di, index + i)));
  return hn::GetLane(hn::SumOfLanes(di, acc));
}

}  // namespace limit::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <thread>

#include "bench_machine.hpp"

namespace limit {
HWY_EXPORT(PacketRays);
HWY_EXPORT(GatherSum);


using Clock = std::chrono::steady_clock;

template <class F> double medianSeconds(int reps, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    const auto a = Clock::now();
    f();
    t.push_back(std::chrono::duration<double>(Clock::now() - a).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

Scene makeScene() {
  Scene s;
  s.voxels.resize(std::size_t(s.nx) * s.ny * s.nz);
  std::mt19937 rng(20261216);
  std::uniform_int_distribution<int> noise(0, 15);
  for (std::int32_t k = 0; k < s.nz; ++k)
    for (std::int32_t j = 0; j < s.ny; ++j)
      for (std::int32_t i = 0; i < s.nx; ++i) {
        const double x = i / 256.0 - 1, y = j / 256.0 - 1, z = k / 109.0 - 1;
        const double r = std::sqrt(x * x + y * y + z * z);
        s.voxels[std::size_t(i + s.nx * (j + s.ny * k))] = std::uint8_t(std::clamp(240 * (1 - r), 0.0, 240.0) + noise(rng));
      }
  for (int e = 0; e < 256; ++e) {
    s.alpha.push_back(0.004f + 0.02f * float(e) / 255.f);
    s.red.push_back(float(e) / 255.f);
    s.green.push_back(0.5f);
    s.blue.push_back(1.f - float(e) / 255.f);
  }
  // 512 × 512 parallel rays at azimuth 30°, elevation 20°, crossing the volume's middle.
  const double az = 30 * M_PI / 180, el = 20 * M_PI / 180;
  s.dx = float(std::cos(el) * std::sin(az)), s.dy = float(std::sin(el)), s.dz = float(std::cos(el) * std::cos(az));
  s.samples = 512;
  for (int v = 0; v < 512; ++v)
    for (int u = 0; u < 512; ++u) {
      const double cx = s.nx / 2.0 + (u - 256) * std::cos(az), cy = s.ny / 2.0 + (v - 256), cz = s.nz / 2.0 - (u - 256) * std::sin(az) * 0.4;
      s.ox.push_back(float(cx - s.dx * 256)), s.oy.push_back(float(cy - s.dy * 256)), s.oz.push_back(float(cz - s.dz * 256));
    }
  s.rays = int(s.ox.size());
  return s;
}

// The scalar loop: the same work one ray at a time.
double scalarRays(const Scene& s) {
  double total = 0;
  const float maxX = float(s.nx - 2), maxY = float(s.ny - 2), maxZ = float(s.nz - 2);
  const std::int64_t sy = s.nx, sz = std::int64_t(s.nx) * s.ny;
  for (int r = 0; r < s.rays; ++r) {
    float x = s.ox[std::size_t(r)], y = s.oy[std::size_t(r)], z = s.oz[std::size_t(r)];
    float tr = 1, cr = 0, cg = 0, cb = 0;
    for (int k = 0; k < s.samples; ++k) {
      const float xc = std::min(std::max(x, 0.f), maxX), yc = std::min(std::max(y, 0.f), maxY),
                  zc = std::min(std::max(z, 0.f), maxZ);
      const int i = int(xc), j = int(yc), kk = int(zc);
      const float fx = xc - float(i), fy = yc - float(j), fz = zc - float(kk);
      const std::uint8_t* p = s.voxels.data() + i + j * sy + kk * sz;
      auto l = [](float a, float b, float f) { return a + f * (b - a); };
      const float v = l(l(l(p[0], p[1], fx), l(p[sy], p[sy + 1], fx), fy),
                        l(l(p[sz], p[sz + 1], fx), l(p[sy + sz], p[sy + sz + 1], fx), fy), fz);
      const int e = int(v);
      const float w = tr * s.alpha[std::size_t(e)];
      cr += w * s.red[std::size_t(e)];
      cg += w * s.green[std::size_t(e)];
      cb += w * s.blue[std::size_t(e)];
      tr -= w;
      x += s.dx, y += s.dy, z += s.dz;
    }
    total += double(1 - tr) + 1e-9 * double(cr + cg + cb);
  }
  return total;
}

}  // namespace limit

using limit::medianSeconds;

int main(int argc, char** argv) {
  int reps = 7;
  for (int a = 1; a < argc; ++a)
    if (std::string(argv[a]) == "--reps" && a + 1 < argc) reps = std::max(1, std::atoi(argv[++a]));
  std::printf("%s, %u hardware threads, load average %s, %s\n", tilecast::bench::cpuModel().c_str(),
              std::thread::hardware_concurrency(), tilecast::bench::loadAverage().c_str(), tilecast::bench::utcNow().c_str());
  std::printf("targets compiled and supported:");
  for (std::int64_t t : hwy::SupportedAndGeneratedTargets()) std::printf(" %s", hwy::TargetName(t));
  std::printf("\nmedians of %d runs, one thread\n\n", reps);

  // Read bandwidth: one pass over 1 GiB.
  {
    std::vector<std::uint64_t> big(std::size_t(1) << 27, 1);
    volatile std::uint64_t sink = 0;
    const double s = medianSeconds(reps, [&] {
      std::uint64_t acc = 0;
      for (std::uint64_t v : big) acc += v;
      sink = sink + acc;
    });
    std::printf("read bandwidth, 1 GiB sequential: %.1f GB/s\n", double(big.size() * 8) / s / 1e9);
  }
  // Gathers: ns per 32-bit lane from a 57 MB working set (the synthetic volume's size) at
  // strided (16 lanes 2 KB apart, as 16 rays of a packet are) and random indices, and from a
  // 32 KB one (L1).
  {
    const std::int64_t n = std::int64_t(1) << 24;
    std::vector<std::int32_t> base(std::size_t(57) << 18);
    std::vector<std::int32_t> coherent(static_cast<std::size_t>(n)), scattered(static_cast<std::size_t>(n)),
        small(static_cast<std::size_t>(n));
    std::mt19937 rng(5);
    for (std::int64_t i = 0; i < n; ++i) {
      coherent[std::size_t(i)] = std::int32_t((i / 16 * 37 + (i % 16) * 512) % std::int64_t(base.size()));
      scattered[std::size_t(i)] = std::int32_t(rng() % base.size());
      small[std::size_t(i)] = std::int32_t(rng() % 8192);
    }
    volatile std::int64_t sink = 0;
    for (const auto& pattern : {std::pair{"L1-resident", &small}, std::pair{"lanes 2 KB apart, 57 MB", &coherent},
                                std::pair{"random, 57 MB", &scattered}}) {
      const std::int32_t* idx = pattern.second->data();
      const double s = medianSeconds(reps, [&] { sink = sink + HWY_DYNAMIC_DISPATCH(limit::GatherSum)(base.data(), idx, n); });
      std::printf("32-bit gathers, %s: %.2f ns per lane\n", pattern.first, s / double(n) * 1e9);
    }
  }
  // The smallest useful sample loop.
  const limit::Scene scene = limit::makeScene();
  const double samples = double(scene.rays) * scene.samples;
  volatile double sink = 0;
  const double scalar = medianSeconds(reps, [&] { sink = sink + limit::scalarRays(scene); });
  const double packet = medianSeconds(reps, [&] { sink = sink + HWY_DYNAMIC_DISPATCH(limit::PacketRays)(scene); });
  std::printf("\nminimal loop (trilinear u8, 1D table, compositing; 512x512 rays x 512 samples):\n");
  std::printf("  scalar:  %.2f ns/sample  (%.0f M samples/s)\n", scalar / samples * 1e9, samples / scalar / 1e6);
  std::printf("  packets: %.2f ns/sample  (%.0f M samples/s), %s\n", packet / samples * 1e9, samples / packet / 1e6,
              hwy::TargetName(hwy::SupportedAndGeneratedTargets().front()));
  return 0;
}
#endif  // HWY_ONCE
