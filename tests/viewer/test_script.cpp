// --script files: every command parses with its arguments; mistakes name the line.
#include <catch2/catch.hpp>

#include "model/script.hpp"

using namespace tilecast::viewer;

TEST_CASE("a script of every command parses, skipping comments and blank lines", "[viewer][script]") {
  const auto c = parseScript(
      "# a comment\n"
      "camera 30 10 1.2\n\n"
      "orbit 5 -5\nzoom 1.5\npan 10 -4\ndrag 300 0 3000\ntf ct-bone\nmode mip\noverlay off\npanel on\n"
      "  wait 250\nwait-complete\nsave-frame f.png\nscreenshot s.png\nstats s.json\n"
      "session-save a.json\nsession-load a.json\nquit\n");
  REQUIRE(c.size() == 17);
  CHECK(c[0].op == ScriptOp::Camera);
  CHECK(c[0].numbers == std::vector<double>{30, 10, 1.2});
  CHECK(c[0].line == 2);
  CHECK(c[4].op == ScriptOp::Drag);
  CHECK(c[4].numbers[2] == 3000);
  CHECK(c[5].text == "ct-bone");
  CHECK(c[7].text == "off");
  CHECK(c[9].op == ScriptOp::Wait);
  CHECK(c[12].op == ScriptOp::Screenshot);
  CHECK(c[12].text == "s.png");
  CHECK(c[8].op == ScriptOp::Panel);
  CHECK(c[16].op == ScriptOp::Quit);
}

TEST_CASE("script mistakes are refused with their line", "[viewer][script]") {
  CHECK_THROWS_WITH(parseScript("camera 1 2 3\nspin 4\n"), Catch::StartsWith("2: unknown command 'spin'"));
  CHECK_THROWS_WITH(parseScript("camera 1 2\n"), Catch::Contains("camera AZ EL ZOOM"));
  CHECK_THROWS_WITH(parseScript("drag 1 2 x\n"), Catch::Contains("'x' is not a number"));
  CHECK_THROWS_WITH(parseScript("drag 1 2 0\n"), Catch::Contains("positive"));
  CHECK_THROWS_WITH(parseScript("camera 1 2 0\n"), Catch::Contains("zoom must be positive"));
  CHECK_THROWS_WITH(parseScript("overlay maybe\n"), Catch::Contains("overlay on|off"));
  CHECK_THROWS_WITH(parseScript("save-frame\n"), Catch::Contains("save-frame FILE.png"));
  CHECK_THROWS_WITH(loadScript("/nonexistent.txt"), Catch::Contains("/nonexistent.txt"));
}
