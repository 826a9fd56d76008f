// Sessions: what the viewer saves comes back the same, and a bad file is refused with the field.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <random>

#include "model/session.hpp"
#include "tilecast/frame_parameters.hpp"
#include "tilecast/phantom.hpp"

using namespace tilecast;
using namespace tilecast::viewer;

TEST_CASE("a session survives a save and a load", "[viewer][session]") {
  Session s;
  s.camera = {33, -12, 1.8, 2.5, -1, false};
  s.tf = EditableTf::from(presetTransferFunction("ct-skin", {0, 3000}, 1000));
  s.settings.mode = BlendMode::Mip;
  s.settings.shade = false;
  s.settings.lighting = {0.1, 0.6, 0.5, 40};
  s.settings.qualityDb = 32;
  s.settings.stepMm = 0.75;
  s.settings.preIntegrate = true;
  s.width = 320;
  s.height = 200;
  s.dose.prescriptionGy = 60;
  s.crop.lo = {0.1, 0.2, 0.3};
  const auto file = std::filesystem::temp_directory_path() / "tilecast-test-session.json";
  saveSession(s, file);
  const Session back = loadSession(file, {0, 3000});
  std::filesystem::remove(file);
  CHECK(back.camera == s.camera);
  REQUIRE(back.tf);
  CHECK(back.tf->colour.size() == s.tf->colour.size());
  CHECK(back.tf->opacity[2].value == s.tf->opacity[2].value);
  CHECK(back.tf->opacity[2].alpha == s.tf->opacity[2].alpha);
  CHECK(back.tf->name == "ct-skin");
  CHECK(back.settings.mode == BlendMode::Mip);
  CHECK_FALSE(back.settings.shade);
  CHECK(back.settings.lighting.shininess == 40);
  CHECK(back.settings.qualityDb == 32);
  CHECK(back.settings.stepMm == 0.75);
  CHECK(back.settings.preIntegrate);
  CHECK((back.width == 320 && back.height == 200));
  CHECK(back.dose.prescriptionGy == 60);
  CHECK(back.crop.lo.y == 0.2);
}

TEST_CASE("a session's errors name the field, or the file", "[viewer][session]") {
  const ValueRange r{0, 1};
  CHECK_THROWS_WITH(sessionFromJson({{"version", 99}}, r), Catch::Contains("version"));
  CHECK_THROWS_WITH(sessionFromJson({{"version", 1}, {"render", {{"mode", "sideways"}}}}, r), Catch::Contains("render.mode"));
  CHECK_THROWS_WITH(sessionFromJson({{"version", 1}, {"render", {{"size", {10}}}}}, r), Catch::Contains("render.size"));
  CHECK_THROWS_WITH(sessionFromJson({{"version", 1}, {"tf", {{"colour", 3}}}}, r), Catch::Contains("colour"));
  CHECK_THROWS_WITH(sessionFromJson({{"version", 1}, {"dose", {{"style", "plaid"}}}}, r), Catch::Contains("dose.style"));
  CHECK_THROWS_WITH(sessionFromJson({{"version", 3}}, r), Catch::Contains("version"));
  CHECK_THROWS_WITH(loadSession("/nonexistent/session.json", r), Catch::Contains("/nonexistent/session.json"));
  const auto file = std::filesystem::temp_directory_path() / "tilecast-test-bad-session.json";
  std::ofstream(file) << "{ not json";
  CHECK_THROWS_WITH(loadSession(file, r), Catch::Contains("not valid JSON"));
  std::filesystem::remove(file);
}

TEST_CASE("a minimal session keeps the defaults and the server's transfer function", "[viewer][session]") {
  const Session s = sessionFromJson({{"version", 1}}, {0, 1});
  CHECK(s.camera == OrbitView{});
  CHECK_FALSE(s.tf);
  CHECK(s.settings.mode == BlendMode::Composite);
  CHECK(s.settings.qualityDb == RenderSettings{}.qualityDb);
  CHECK(s.width == 0);
}

namespace {

// A scene of a CT, a dose and a structure, each on the CT's grid.
Scene planScene(bool dose, bool structure) {
  auto ct = std::make_shared<const Volume>(makeSheppLogan(16));
  Scene scene = Scene::single(ct, defaultTransferFunction(*ct), "ct");
  if (dose) scene.add({"dose", FieldKind::Dose, ct, {}});
  if (structure) scene.add({"s", FieldKind::Structure, ct, {}});
  return scene;
}

// What a server does with the fields: applied on top of its state, then the frame is made.
void applyAsServer(const nlohmann::json& fields, FrameParameters& state, const Scene& scene) {
  applyParameters(ParameterSet::fromJson(fields.dump(), ParameterRequest::Params), state);
  makeFrameRequest(state, scene);
}

}  // namespace

TEST_CASE("the dose panel's requests are accepted by a server in every combination it offers",
          "[viewer][session][dose]") {
  for (bool dose : {false, true})
    for (bool structure : {false, true}) {
      const Scene scene = planScene(dose, structure);
      FrameParameters state;  // one server's state through every change, as a viewer makes them
      for (const char* style : {"isodose", "colormap", "surfaces", "isodose"})
        for (const char* structures : {"surfaces", "outlines"})
          for (double surfaceOpacity : {0.3, 0.65})
            for (bool shown : {true, false}) {
              DoseDisplay d;
              d.style = style;
              d.structureStyle = structures;
              d.surfaceOpacity = surfaceOpacity;
              d.enabled = shown;
              d.colourMap = "hot";
              d.prescriptionGy = 60;
              d.isodosePercent = {30, 95};
              const nlohmann::json fields = doseParams(d, dose, structure);
              INFO("dose " << dose << " structure " << structure << ": " << fields.dump());
              CHECK_NOTHROW(applyAsServer(fields, state, scene));
              if (!dose) continue;
              const DoseRendering& got = state.settings.dose;
              CHECK(toString(got.style) == std::string(style));
              CHECK(got.prescriptionGy == 60);
              if (d.style == "colormap") CHECK(got.colourMap == "hot");
              if (d.style != "colormap") CHECK(got.levelsPercent == d.isodosePercent);
              if (d.style != "surfaces") CHECK(got.opacityPerMm == (shown ? d.opacityPerMm : 0.0));
              // And the panel shows what the server now has.
              const DoseDisplay back = doseDisplayOf(got);
              CHECK(back.style == d.style);
              CHECK(back.enabled == (shown || d.style == "surfaces"));
            }
      if (!dose && !structure) CHECK(doseParams(DoseDisplay{}, false, false).empty());
    }
}

TEST_CASE("the crop box's clip planes keep the voxels whose coordinates lie in its fractions",
          "[viewer][session][clip]") {
  Grid g;
  g.dims = {40, 30, 20};
  g.spacingMm = {0.8, 1.1, 2.5};
  // Oblique and not even orthogonal: the faces are not normal to the voxel axes.
  g.direction = Mat3::fromColumns(normalize({1, 0.2, 0}), normalize({-0.3, 1, 0.1}), normalize({0.1, 0.2, 1}));
  g.originMm = {-12, 40, 7};
  CropBox crop;
  crop.enabled = true;
  crop.lo = {0.1, 0.25, 0.4};
  crop.hi = {0.7, 0.9, 0.55};
  const nlohmann::json planes = cropParams(crop, g)["clip"];
  REQUIRE(planes.size() == 6);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.1, 1.1);
  int inside = 0, outside = 0;
  for (int n = 0; n < 20000; ++n) {
    const Vec3 f{u(rng), u(rng), u(rng)};
    Vec3 voxel;
    for (int a = 0; a < 3; ++a) voxel[a] = -0.5 + f[a] * double(g.dims[std::size_t(a)]);
    const Vec3 p = g.worldFromVoxel(voxel);
    double margin = 1e300;  // the smallest distance of p inside any plane (negative: outside it)
    for (const auto& c : planes) margin = std::min(margin, c[0].get<double>() * p.x + c[1].get<double>() * p.y +
                                                              c[2].get<double>() * p.z - c[3].get<double>());
    bool in = true;
    for (int a = 0; a < 3; ++a) in = in && f[a] >= crop.lo[a] && f[a] <= crop.hi[a];
    if (std::abs(margin) < 1e-9) continue;  // on a face
    INFO("fractions " << f.x << " " << f.y << " " << f.z);
    CHECK((margin > 0) == in);
    (in ? inside : outside)++;
  }
  CHECK(inside > 300);
  CHECK(outside > 10000);
  // Accepted by a server as they are; off is no plane at all.
  FrameParameters state;
  applyParameters(ParameterSet::fromJson(cropParams(crop, g).dump(), ParameterRequest::Params), state);
  CHECK(state.settings.clipPlanes.size() == 6);
  crop.enabled = false;
  CHECK(cropParams(crop, g)["clip"].empty());
}

TEST_CASE("a session keeps the dose's look, and a version 1 session loads", "[viewer][session][dose]") {
  Session s;
  s.dose.style = "surfaces";
  s.dose.colourMap = "red";
  s.dose.isodosePercent = {60, 100};
  s.dose.opacityPerMm = 0.2;
  s.dose.surfaceOpacity = 0.45;
  s.dose.structureStyle = "outlines";
  s.dose.enabled = false;
  const Session back = sessionFromJson(toJson(s), {0, 1});
  CHECK(back.dose.style == "surfaces");
  CHECK(back.dose.colourMap == "red");
  CHECK(back.dose.isodosePercent == std::vector<double>{60, 100});
  CHECK(back.dose.opacityPerMm == 0.2);
  CHECK(back.dose.surfaceOpacity == 0.45);
  CHECK(back.dose.structureStyle == "outlines");
  CHECK_FALSE(back.dose.enabled);
  // Version 1: "colour-wash" is the colour map, levels in any order, its opacity not kept.
  const Session v1 = sessionFromJson(
      {{"version", 1},
       {"dose", {{"style", "colour-wash"}, {"isodosePercent", {107, 100, 95, 50}}, {"opacity", 0.5}, {"prescriptionGy", 70}}}},
      {0, 1});
  CHECK(v1.dose.style == "colormap");
  CHECK(v1.dose.isodosePercent == std::vector<double>{50, 95, 100, 107});
  CHECK(v1.dose.opacityPerMm == DoseDisplay{}.opacityPerMm);
  CHECK(v1.dose.prescriptionGy == 70);
  for (auto [dose, field] : {std::pair{nlohmann::json{{"style", "colour-wash"}}, "dose.style"},
                             std::pair{nlohmann::json{{"colourMap", "cold"}}, "dose.colourMap"},
                             std::pair{nlohmann::json{{"isodosePercent", nlohmann::json::array()}}, "dose.isodosePercent"},
                             std::pair{nlohmann::json{{"isodosePercent", {0.5, 50}}}, "dose.isodosePercent"},
                             std::pair{nlohmann::json{{"opacityPerMm", 30}}, "dose.opacityPerMm"},
                             std::pair{nlohmann::json{{"structureStyle", "lines"}}, "dose.structureStyle"}}) {
    INFO(dose.dump());
    CHECK_THROWS_WITH(sessionFromJson({{"version", 2}, {"dose", dose}}, {0, 1}), Catch::Contains(field));
  }
  CHECK_THROWS_WITH(sessionFromJson({{"version", 2}, {"crop", {{"lo", {0.5, 0, 0}}, {"hi", {0.4, 1, 1}}}}}, {0, 1}),
                    Catch::Contains("crop"));
}
