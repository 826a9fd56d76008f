// A program written against the installed package, as an embedder would: a one-shot render, a
// progressive Engine feeding its own TileSink, an engine in the program's own oneTBB arena, and
// the wire codec from encoding a tile-level to the viewer's model, and a DICOM series loaded from
// the folder given as the argument (tests/consumer/write_series.cpp writes it). Exit 0 when every
// check holds.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <mutex>
#include <string>

#include <tbb/task_arena.h>

#include <tilecast/engine_tbb.hpp>
#include <tilecast/tilecast.hpp>
#include <tilecast/transport/packet.hpp>
#include <tilecast/transport/progressive_image.hpp>

static_assert(TILECAST_VERSION >= 100, "the version macro is defined and at least 0.1.0");

namespace {

int failures = 0;

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "tilecast_consumer: %s\n", what);
    ++failures;
  }
}

// Every tile-level goes through the wire format into a viewer's picture of the frame.
class WireSink : public tilecast::TileSink {
 public:
  WireSink(int width, int height, tilecast::Refinement refinement) : m_image(1, width, height, refinement) {}
  void deliver(const tilecast::TileLevel& t) override {
    namespace tt = tilecast::transport;
    const std::vector<std::uint8_t> pixels = tt::packPixels(t, tt::PixelFormat::Rgba8);
    std::lock_guard lock(m_mutex);
    tt::MessageBuilder builder;
    tt::MessageHeader header;
    header.epoch = t.epoch;
    header.width = std::uint16_t(m_image.width());
    header.height = std::uint16_t(m_image.height());
    header.refinement = t.refinement;
    builder.begin(header);
    if (t.fill) builder.addFill(std::uint16_t(t.tileX), std::uint16_t(t.tileY), std::uint32_t(t.width * t.height), pixels);
    else builder.add(std::uint16_t(t.tileX), std::uint16_t(t.tileY), std::uint8_t(t.level), std::uint32_t(t.pixelCount), pixels);
    const std::vector<std::uint8_t> bytes = builder.finish();
    for (const tt::TileRecord& r : tt::decodeMessage(bytes).records) m_image.apply(r);
  }
  tilecast::transport::ProgressiveImage image() {
    std::lock_guard lock(m_mutex);
    return m_image;
  }

 private:
  std::mutex m_mutex;
  tilecast::transport::ProgressiveImage m_image;
};

}  // namespace

// The series tilecast_write_series writes: 4 axial slices of 3 × 4, slice k −24 + 10k HU.
void checkDicomSeries(const char* folder) {
  const tilecast::Volume v = tilecast::loadVolume(folder);
  const tilecast::Grid& g = v.grid();
  std::printf("DICOM series: %lld x %lld x %lld, spacing %.2f %.2f %.2f mm, %s\n", (long long)g.dims[0],
              (long long)g.dims[1], (long long)g.dims[2], g.spacingMm.x, g.spacingMm.y, g.spacingMm.z,
              v.metadata.modality.c_str());
  check(g.dims[0] == 3 && g.dims[1] == 4 && g.dims[2] == 4, "the series is 3 x 4 x 4");
  auto near = [](double a, double b) { return std::abs(a - b) < 1e-6; };
  check(near(g.spacingMm.x, 0.75) && near(g.spacingMm.y, 0.5) && near(g.spacingMm.z, 2.5),
        "the series is spaced 0.75, 0.5 (PixelSpacing) and 2.5 mm (the positions)");
  check(near(g.originMm.x, -10) && near(g.originMm.y, 20) && near(g.originMm.z, -30), "the series starts at its first position");
  check(g.hasPatientSpace && v.metadata.modality == "CT" && v.metadata.units == "HU", "the series is CT in HU, in patient space");
  for (int k = 0; k < 4; ++k) check(v.value(1, 2, k) == -24 + 10 * k, "slice k holds -24 + 10k HU");
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: tilecast_consumer DICOM_FOLDER\n");
    return 2;
  }
  try {
    checkDicomSeries(argv[1]);
    check(std::string(tilecast::versionString()) == TILECAST_VERSION_STRING, "the library's version is the headers'");
    auto volume = std::make_shared<const tilecast::Volume>(tilecast::makePhantom("sphere", 32));
    const tilecast::ValueRange range = volume->range();
    // A plain white ramp, so the checks do not depend on how a preset is tuned.
    const tilecast::TransferFunction tf({{range.lo, {1, 1, 1}}, {range.hi, {1, 1, 1}}},
                                        {{range.lo, 0.0}, {range.hi, 0.5}});
    const tilecast::Scene scene = tilecast::Scene::single(volume, tf);
    const tilecast::Camera camera = tilecast::Camera::orbit(volume->grid(), 0, 0, 1);
    const tilecast::RenderSettings settings;  // composite, shaded, black background
    const tilecast::ImageSize size{64, 48};
    const tilecast::Image oneShot = tilecast::render(scene, camera, settings, size);
    const float* centre = oneShot.pixel(32, 24);
    const float* corner = oneShot.pixel(0, 0);
    std::printf("centre rgba %.3f %.3f %.3f %.3f, corner rgba %.3f %.3f %.3f %.3f\n", centre[0], centre[1],
                centre[2], centre[3], corner[0], corner[1], corner[2], corner[3]);
    check(centre[3] > 0.f && (centre[0] > 0.f || centre[1] > 0.f || centre[2] > 0.f), "the centre should show the sphere");
    check(corner[0] == 0.f && corner[1] == 0.f && corner[2] == 0.f && corner[3] == 0.f, "the corner should be background");

    // Progressive frames through the installed Engine, one in the program's own arena.
    tilecast::FrameRequest request;
    request.scene = scene;
    request.camera = camera;
    request.settings = settings;
    request.size = size;
    request.refinement = tilecast::Refinement::fromLevels(4);
    tbb::task_arena arena(2);
    auto inArena = tilecast::makeEngine(scene, arena);
    tilecast::Engine own(scene, tilecast::EngineOptions{2});
    for (tilecast::Engine* engine : {inArena.get(), &own}) {
      auto assembler = std::make_shared<tilecast::ImageAssembler>(size, request.refinement);
      auto wire = std::make_shared<WireSink>(size.width, size.height, request.refinement);
      tilecast::RenderHandle a = engine->render(request, assembler);
      a.wait();
      tilecast::RenderHandle b = engine->render(request, wire);
      b.wait();
      const tilecast::Image progressive = assembler->image();
      check(!a.stats().cancelled && a.progress() == 1.0, "a progressive frame completes");
      check(std::memcmp(progressive.rgba.data(), oneShot.rgba.data(), oneShot.rgba.size() * sizeof(float)) == 0,
            "the progressive frame equals the one-shot image bit for bit");
      tilecast::TileLevel whole;
      whole.rgba = oneShot.rgba;
      whole.pixelCount = size.width * size.height;
      const tilecast::transport::ProgressiveImage viewed = wire->image();
      check(viewed.complete(), "the viewer's model is complete");
      check(viewed.rgba8() == tilecast::transport::packPixels(whole, tilecast::transport::PixelFormat::Rgba8),
            "the frame through the wire format equals the one-shot image in RGBA8");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tilecast_consumer: %s\n", e.what());
    return 1;
  }
  return failures == 0 ? 0 : 1;
}
