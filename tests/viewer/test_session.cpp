// Sessions: what the viewer saves comes back the same, and a bad file is refused with the field.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "model/session.hpp"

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
