// The one parameter description: parsing from JSON and command-line text, every refusal naming
// its parameter, combinations checked where they apply, and the settings rules the description
// leaves to resolveSettings (the smallest step, the sample budget, the largest image).
#include <catch2/catch.hpp>

#include <set>
#include <string>

#include "render_test_util.hpp"
#include "tilecast/tilecast.hpp"
#include "../error_text.hpp"

using namespace tilecast;
using tilecast::test::bitEqual;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

using tilecast::test::errorOf;

namespace {
ParameterSet json(const std::string& text, ParameterRequest request = ParameterRequest::Params) {
  return ParameterSet::fromJson(text, request);
}

FrameParameters applied(const ParameterSet& given) {
  FrameParameters p;
  applyParameters(given, p);
  return p;
}

}  // namespace

TEST_CASE("the description is one consistent table", "[engine][parameters]") {
  std::set<std::string_view> names, options;
  for (const ParameterDescription& p : parameterDescriptions()) {
    INFO(p.name);
    CHECK(names.insert(p.name).second);
    CHECK(options.insert(p.option).second);
    CHECK(!p.help.empty());
    CHECK(p.modes != 0);
    CHECK(findParameter(p.name) == &p);
    if (p.type == ParameterType::Number || p.type == ParameterType::Integer || p.type == ParameterType::Numbers)
      CHECK(p.min < p.max);
    if (p.type == ParameterType::Numbers) CHECK(p.count >= 2);
  }
  // The command line's inputs: described alike, carried by no request, their options distinct.
  for (const ParameterDescription& p : inputParameterDescriptions()) {
    INFO(p.name);
    CHECK(names.insert(p.name).second);
    CHECK(options.insert(p.option).second);
    CHECK(!p.help.empty());
    CHECK(p.request == ParameterRequest::Input);
    CHECK(findInputParameter(p.name) == &p);
    CHECK(findParameter(p.name) == nullptr);
    CHECK_THROWS_WITH(ParameterSet::fromJson("{\"" + std::string(p.name) + "\": 1}", ParameterRequest::Params),
                      StartsWith(std::string(p.name) + ": "));
  }
  for (const char* n : {"series", "dose", "structures", "names", "labels", "allowFrameMismatch", "rawDims"})
    CHECK(findInputParameter(n));
  // The parameters the other issues need live here too.
  for (const char* n : {"quality", "light", "tile", "window", "size"}) CHECK(findParameter(n));
  CHECK(findParameter("size")->max == kMaxImageSide);
  CHECK(findParameter("stepMm") == nullptr);  // one name per parameter: step
}

TEST_CASE("JSON fields are parsed, typed and ranged, and refusals name the field", "[engine][parameters]") {
  ParameterSet ok = json(R"({"type": "set_params", "id": 4, "step": 0.5, "shade": false, "size": [64, 32],
                             "background": [0, 0.5, 1], "mode": "mip", "window": [-10, 20]})");
  CHECK(ok.get("step").numbers == std::vector<double>{0.5});
  CHECK_FALSE(ok.get("shade").flag);
  CHECK(ok.get("size").numbers == std::vector<double>{64, 32});
  CHECK(ok.get("mode").text == "mip");
  CHECK_FALSE(ok.has("type"));
  struct Bad {
    const char* body;
    const char* field;
    const char* says;
  };
  for (Bad b : {Bad{R"({"window": "x", "stepMm": 1})", "stepMm", "not a field of set_params"},
                Bad{R"({"azimuth": 10})", "azimuth", "belongs to set_camera"},
                Bad{R"({"shade": "yes"})", "shade", "expected true or false"},
                Bad{R"({"shade": null})", "shade", "expected true or false"},
                Bad{R"({"step": "0.5"})", "step", "expected a number"},
                Bad{R"({"step": 1e400})", "request", "overflow"},
                Bad{R"({"step": -1})", "step", "must be in 0..1000 mm"},
                Bad{R"({"background": [1e308, -1e308, 5]})", "background", "value 1 must be in 0..1"},
                Bad{R"({"background": [0, 0]})", "background", "3 numbers"},
                Bad{R"({"background": [0, "a", 0]})", "background", "value 2 is not a number"},
                Bad{R"({"size": [16384, 16]})", "size", "value 1 must be in 1..8192"},
                Bad{R"({"size": [64.5, 16]})", "size", "whole number"},
                Bad{R"({"levels": 2.5})", "levels", "whole number"},
                Bad{R"({"mode": "hologram"})", "mode", "expected one of composite"},
                Bad{R"({"mode": 3})", "mode", "expected a string"}}) {
    INFO(b.body);
    const std::string e = errorOf([&] { json(b.body); });
    CHECK_THAT(e, StartsWith(std::string(b.field) + ":") && Contains(b.says));
  }
  CHECK_THAT(errorOf([] { json(R"({"tf": "nope"})", ParameterRequest::TransferFunction); }),
             StartsWith("tf: unknown preset") && Contains("ct-bone"));
  CHECK(json(R"({"tf": {"colour": [[0, 1, 1, 1]], "opacity": [[0, 1]]}})", ParameterRequest::TransferFunction)
            .get("tf")
            .json);
  CHECK(std::isnan(json(R"({"huOffset": "auto"})", ParameterRequest::TransferFunction).get("huOffset").numbers[0]));
  CHECK_THAT(errorOf([] { json("[1, 2]"); }), StartsWith("request: expected a JSON object"));
  CHECK_THAT(errorOf([] { json("{nope"); }), StartsWith("request: not valid JSON"));
}

TEST_CASE("nesting is bounded before anything parses it", "[engine][parameters]") {
  // Printing or destroying a deeply nested value recurses once per level: a stack overflow.
  const std::string deep = std::string(20000, '[') + std::string(20000, ']');
  CHECK_THAT(errorOf([&] { checkJsonNesting(deep); }), Contains("nested deeper than 16"));
  CHECK_THAT(errorOf([&] { json(R"({"background": )" + deep + "}"); }), StartsWith("json: nested deeper"));
  CHECK_THAT(errorOf([&] { parseTransferFunction(R"({"colour": )" + deep + "}", {0, 1}); }), Contains("nested"));
  CHECK_NOTHROW(checkJsonNesting(R"({"a": "[[[[[[[[[[[[[[[[[[[[[[[[[[\"[[[[[[[["})"));  // brackets in a string
  CHECK_NOTHROW(checkJsonNesting(std::string(16, '[') + std::string(16, ']')));
}

TEST_CASE("command-line text is parsed by the same types and ranges", "[engine][parameters]") {
  ParameterSet s;
  s.setText("size", "640x480");
  s.setText("shade", "off");
  s.setText("background", "0.1,0.2,0.3");
  s.setText("huOffset", "auto");
  CHECK(s.get("size").numbers == std::vector<double>{640, 480});
  CHECK_FALSE(s.get("shade").flag);
  for (auto [name, text, says] : {std::tuple{"size", "640x", "2 numbers"}, std::tuple{"size", "0x5", "1..8192"},
                                  std::tuple{"size", "banana", "2 numbers"}, std::tuple{"step", "1e999", "finite"},
                                  std::tuple{"step", " 1", "expected a number"}, std::tuple{"shade", "maybe", "on or off"},
                                  std::tuple{"eye", "1,2", "3 numbers"}, std::tuple{"tf", "nope", "unknown preset"},
                                  std::tuple{"tf", "/no/such/tf.json", "cannot open"}}) {
    INFO(name << " " << text);
    CHECK_THAT(errorOf([&, n = name, t = text] { s.setText(n, t); }), StartsWith(std::string(name) + ":") && Contains(says));
  }
}

TEST_CASE("conflicting and meaningless parameters are refused, naming one of them", "[engine][parameters]") {
  auto refused = [](const char* body, ParameterRequest r) { return errorOf([&] { applied(json(body, r)); }); };
  const auto P = ParameterRequest::Params, C = ParameterRequest::Camera, TF = ParameterRequest::TransferFunction;
  CHECK_THAT(refused(R"({"mu": 0.1})", P), StartsWith("mu: has no meaning in mode composite"));
  CHECK_THAT(refused(R"({"mode": "mip", "shade": true})", P), StartsWith("shade: has no meaning in mode mip"));
  CHECK_THAT(refused(R"({"mode": "xray", "window": [0, 1]})", P), StartsWith("window: has no meaning in mode xray"));
  CHECK_THAT(refused(R"({"iso": 3})", P), StartsWith("iso: has no meaning in mode composite"));
  CHECK_THAT(refused(R"({"levels": 5, "tile": 8})", P), StartsWith("tile:") && Contains("multiple"));
  CHECK_THAT(refused(R"({"tile": 12})", P), StartsWith("tile:") && Contains("power of two"));
  CHECK_THAT(refused(R"({"blockSize": 4})", P), StartsWith("blockSize: has no meaning with the linear layout"));
  CHECK_THAT(refused(R"({"skip": false, "macrocell": 4})", P), StartsWith("macrocell: has no meaning"));
  CHECK_THAT(refused(R"({"window": [5, 5]})", P), StartsWith("window: LO must be below HI"));
  CHECK_THAT(refused(R"({"light": [2, 0.5, 0.5, 8]})", P), StartsWith("light: ambient, diffuse and specular"));
  CHECK_THAT(refused(R"({"azimuth": 10, "eye": [0, 0, 9]})", C), StartsWith("azimuth: conflicts with eye"));
  CHECK_THAT(refused(R"({"eye": [0, 0, 9]})", C), StartsWith("eye: a look-at camera needs eye and lookAt"));
  CHECK_THAT(refused(R"({"ortho": true, "fov": 20})", C), StartsWith("fov: has no meaning for an orthographic orbit"));
  CHECK_THAT(refused(R"({"tf": {"colour": [[0, 1, 1, 1]], "opacity": [[0, 1]]}, "huOffset": 5})", TF),
             StartsWith("huOffset: moves the CT presets only"));
  // What is given together with what it needs passes; earlier state never makes a request fail.
  FrameParameters p = applied(json(R"({"mode": "iso", "iso": 3, "shade": false})", P));
  CHECK(p.settings.mode == BlendMode::Iso);
  CHECK_FALSE(p.isoFromData);
  applyParameters(json(R"({"mode": "mip"})", P), p);  // shade and iso stay set, unused: fine
  CHECK(p.settings.mode == BlendMode::Mip);
  FrameParameters look = applied(json(R"({"eye": [0, 0, 900], "lookAt": [0, 0, 0], "ortho": true, "fov": 20})", C));
  CHECK(look.view.lookAt);
  applyParameters(json(R"({"eye": [0, 10, 900]})", C), look);  // a look-at camera keeps its point
  CHECK(look.view.lookAtPoint.z == 0);
  // A refusal leaves the state as it was.
  const FrameParameters before = look;
  CHECK_THROWS(applyParameters(json(R"({"fov": 20, "azimuth": 5, "eye": [1, 1, 1]})", C), look));
  CHECK(look.view.eye.y == before.view.eye.y);
  CHECK(look.view.lookAt);
}

TEST_CASE("crop boxes and clip planes: JSON, command line, none, and the refusals", "[engine][parameters][clip]") {
  const auto P = ParameterRequest::Params;
  FrameParameters p = applied(json(R"({"crop": [-10, 10, -20, 5, 0, 30], "clip": [[0, 0, 1, 4], [1, -1, 0, -2.5]]})", P));
  CHECK(p.settings.cropped);
  CHECK(p.settings.crop.lo.y == -20);
  CHECK(p.settings.crop.hi.z == 30);
  REQUIRE(p.settings.clipPlanes.size() == 2);
  CHECK(p.settings.clipPlanes[1].normal.y == -1);
  CHECK(p.settings.clipPlanes[1].offsetMm == -2.5);
  // [] takes them away again; a request without them leaves them as they are.
  applyParameters(json(R"({"shade": false})", P), p);
  CHECK(p.settings.clipPlanes.size() == 2);
  applyParameters(json(R"({"crop": [], "clip": []})", P), p);
  CHECK_FALSE(p.settings.cropped);
  CHECK(p.settings.clipPlanes.empty());
  // The command line: a repeated --clip arrives as "a,b,c,d;e,f,g,h"; "none" is none.
  ParameterSet text;
  text.setText("crop", "-10,10,-20,5,0,30");
  text.setText("clip", "0,0,1,4;1,-1,0,-2.5");
  FrameParameters q = applied(text);
  CHECK(q.settings.crop.lo.x == p.settings.crop.lo.x);
  CHECK(q.settings.clipPlanes.size() == 2);
  text.setText("crop", "none");
  text.setText("clip", "none");
  applyParameters(text, q);
  CHECK_FALSE(q.settings.cropped);
  CHECK(q.settings.clipPlanes.empty());
  struct Bad {
    const char* body;
    const char* says;
  };
  for (Bad b : {Bad{R"({"crop": [1, 0, 0, 1, 0, 1]})", "crop: X0 must be below X1"},
                Bad{R"({"crop": [0, 1, 0, 1, 5, 5]})", "crop: Z0 must be below Z1"},
                Bad{R"({"crop": [0, 1, 0, 1]})", "crop: expected an array of 6 numbers or []"},
                Bad{R"({"crop": [0, 1, 0, 1, 0, 1e9]})", "crop: value 6 must be in"},
                Bad{R"({"clip": [0, 0, 1, 4]})", "clip: list 1 must be an array of 4 numbers"},
                Bad{R"({"clip": [[0, 0, 1]]})", "clip: list 1 must be an array of 4 numbers"},
                Bad{R"({"clip": [[0, 0, 1, 4], [0, "z", 1, 4]]})", "clip: list 2 value 2 is not a number"},
                Bad{R"({"clip": [[0, 0, 0, 4]]})", "clip: plane 1 has a zero normal"},
                Bad{R"({"clip": {"n": 1}})", "clip: expected an array of arrays"},
                Bad{R"({"clip": [[0,0,1,0],[0,0,1,0],[0,0,1,0],[0,0,1,0],[0,0,1,0],[0,0,1,0],[0,0,1,0]]})",
                    "clip: at most 6 lists of 4 numbers"}}) {
    INFO(b.body);
    CHECK_THAT(errorOf([&] { applied(json(b.body, P)); }), StartsWith(b.says));
  }
  ParameterSet t;
  for (auto [name, value, says] : {std::tuple{"clip", "0,0,1", "list 1: expected 4 numbers"},
                                   std::tuple{"clip", "0,0,1,2;", "list 2: expected 4 numbers"},
                                   std::tuple{"clip", "0,0,1,1e9", "list 1 value 4 must be in"},
                                   std::tuple{"crop", "0,1,0,1,0", "expected 6 numbers"}}) {
    INFO(value);
    CHECK_THAT(errorOf([&, n = name, v = value] { t.setText(n, v); }), StartsWith(std::string(name) + ": " + says));
  }
}

TEST_CASE("isodose levels: a list of ascending percentages, refused where it means nothing",
          "[engine][parameters][surfaces]") {
  const auto P = ParameterRequest::Params;
  FrameParameters p = applied(json(R"({"isodose": [90, 100.5]})", P));
  CHECK(p.settings.dose.levelsPercent == std::vector<double>{90, 100.5});
  ParameterSet t;
  t.setText("isodose", "20,50,107");
  CHECK(applied(t).settings.dose.levelsPercent == std::vector<double>{20, 50, 107});
  for (auto [body, says] : {std::pair{R"({"isodose": []})", "isodose: expected an array of 1 to 8 numbers"},
                            std::pair{R"({"isodose": [1,2,3,4,5,6,7,8,9]})", "isodose: expected an array of 1 to 8"},
                            std::pair{R"({"isodose": [50, 40]})", "isodose: levels must be ascending"},
                            std::pair{R"({"isodose": [0]})", "isodose: value 1 must be in 1..1000"},
                            std::pair{R"({"isodose": [95], "doseStyle": "colormap"})", "isodose: has no meaning for the colormap"}}) {
    INFO(body);
    CHECK_THAT(errorOf([&, b = body] { applied(json(b, P)); }), StartsWith(says));
  }
  CHECK_THAT(errorOf([&] { t.setText("isodose", "50,,60"); }), StartsWith("isodose: expected 1 to 8 numbers"));
  // The body: a flag, and its value only with it.
  FrameParameters body = applied(json(R"({"doseInBody": true, "bodyValue": 600})", P));
  CHECK(body.settings.dose.insideBody);
  CHECK(body.settings.dose.bodyValue == 600);
  CHECK_THAT(errorOf([&] { applied(json(R"({"bodyValue": 600})", P)); }), StartsWith("bodyValue: has no meaning"));
}

TEST_CASE("a dose transfer function: a colour map by name or a function, refused where it means nothing",
          "[engine][parameters][fusion]") {
  const auto P = ParameterRequest::Params;
  FrameParameters hot = applied(json(R"({"doseStyle": "colormap", "doseTf": "hot", "doseOpacity": 0.2})", P));
  CHECK(hot.settings.dose.colourMap == "hot");
  CHECK(hot.settings.dose.transferFunction.colourPoints().empty());
  const char* own = R"({"doseStyle": "colormap", "doseTf": {"colour": [[0, 1, 0, 0]], "opacity": [[50, 0], [100, 0.4]]}})";
  FrameParameters fn = applied(json(own, P));
  REQUIRE(fn.settings.dose.transferFunction.opacityPoints().size() == 2);
  CHECK(fn.settings.dose.transferFunction.opacityPoints()[1].value == 100);  // in %, as given
  // A preset name after a function puts the function away.
  applyParameters(json(R"({"doseTf": "red"})", P), fn);
  CHECK(fn.settings.dose.transferFunction.colourPoints().empty());
  CHECK(fn.settings.dose.colourMap == "red");
  ParameterSet t;
  t.setText("doseTf", "wash");
  t.setText("doseStyle", "colormap");
  CHECK(applied(t).settings.dose.colourMap == "wash");
  // The parameter's presets are the engine's colour maps, every one of them, in its order.
  std::string maps;
  for (std::string_view m : doseColourMapNames()) maps += (maps.empty() ? "" : "|") + std::string(m);
  CHECK(findParameter("doseTf")->choices == maps);
  for (std::string_view m : doseColourMapNames()) {
    const std::string body = std::string(R"({"doseStyle": "colormap", "doseTf": ")") + std::string(m) + R"("})";
    CHECK(applied(json(body, P)).settings.dose.colourMap == m);
  }
  for (auto [body, says] :
       {std::pair{R"({"doseTf": "hot"})", "doseTf: has no meaning for the isodose style"},
        std::pair{R"({"doseStyle": "surfaces", "doseTf": "hot"})", "doseTf: has no meaning for the surfaces style"},
        std::pair{R"({"doseStyle": "colormap", "doseTf": "ct-bone"})", "doseTf: unknown preset \"ct-bone\" (known: wash, hot, red)"},
        std::pair{R"({"doseStyle": "colormap", "doseTf": 3})", "doseTf: expected a preset name or a transfer-function object"},
        std::pair{R"({"doseStyle": "colormap", "doseTf": {"colour": [[0, 2, 0, 0]], "opacity": [[0, 0]]}})",
                  "doseTf: doseTf: colour"},
        std::pair{R"({"doseStyle": "colormap", "doseTf": {"colour": [[0, 1, 0, 0]], "opacity": [[0, 0]]}, "doseFloor": 5})",
                  "doseFloor: has no meaning with a dose transfer function"}}) {
    INFO(body);
    CHECK_THAT(errorOf([&, b = body] { applied(json(b, P)); }), StartsWith(says));
  }
  FrameParameters fn2 = applied(json(own, P));
  CHECK_THAT(errorOf([&] { applyParameters(json(R"({"doseOpacity": 0.3})", P), fn2); }),
             StartsWith("doseOpacity: has no meaning with a dose transfer function"));
  // Without a dose field, a colour map other than the default means nothing.
  auto ct = std::make_shared<const Volume>(makeSheppLogan(16));
  CHECK_THAT(errorOf([&] { makeFrameRequest(applied(json(R"({"doseTf": "hot", "doseStyle": "colormap"})", P)),
                                            Scene::single(ct, {}, "ct")); }),
             StartsWith("doseStyle: has no meaning: the scene has no dose field"));
  FrameParameters only = applied(json(R"({"doseTf": "hot", "doseStyle": "colormap"})", P));
  applyParameters(json(R"({"doseTf": "red"})", P), only);
  CHECK_THAT(errorOf([&] { makeFrameRequest(only, Scene::single(ct, {}, "ct")); }),
             StartsWith("doseTf: has no meaning: the scene has no dose field"));
  // What is checked against the scene is what was given last, not the state it leaves.
  applyParameters(json(R"({"azimuth": 10})", ParameterRequest::Camera), only);
  CHECK(only.settings.dose.colourMap == "red");
  CHECK(errorOf([&] { makeFrameRequest(only, Scene::single(ct, {}, "ct")); }) == "(no error)");
  RenderSettings noDose;
  noDose.dose.colourMap = "cold";
  CHECK_THAT(errorOf([&] { checkDoseAndRegion(noDose); }), StartsWith("doseTf: unknown dose colour map 'cold'"));
}

TEST_CASE("a tiny or budget-breaking step is refused by resolveSettings, whoever chose it",
          "[engine][parameters][step]") {
  // Finding 6 of issue 12: 1e-300 mm passed a >= 0 check, became 0 as a float and rendered
  // black; 1e-4 mm made a 128x128 frame take over 15 s.
  const auto v = std::make_shared<const Volume>(makeSheppLogan(64));
  const Scene scene = Scene::single(v, defaultTransferFunction(*v));
  RenderSettings s;
  for (double step : {1e-300, 1e-4}) {
    s.stepMm = step;
    INFO("step " << step);
    CHECK_THAT(errorOf([&] { resolveSettings(s, scene, {128, 128}); }), StartsWith("step:"));
  }
  s.stepMm = 0;
  CHECK(resolveSettings(s, scene, {128, 128}).stepMm == 0);  // left to the quality control
  s.qualityDb = 0;
  CHECK(resolveSettings(s, scene, {128, 128}).stepMm == 0.5 * minComponent(v->grid().spacingMm));
  s.qualityDb = 45;
  // The budget: the volume's diagonal over the step, at most 2^18 samples a pixel.
  const double minStep = kMinStepVoxels * minComponent(v->grid().spacingMm);
  s.stepMm = minStep * 1.01;
  CHECK_THAT(errorOf([&] { resolveSettings(s, scene, {16, 16}); }), Contains("budget"));
  s.stepMm = 2 * v->grid().radiusMm() / kMaxSamplesPerPixel * 1.01;
  CHECK_NOTHROW(resolveSettings(s, scene, {16, 16}));
  // One maximum image size everywhere.
  s.stepMm = 0;
  CHECK_NOTHROW(resolveSettings(s, scene, {kMaxImageSide, 1}));
  CHECK_THAT(errorOf([&] { resolveSettings(s, scene, {kMaxImageSide + 1, 1}); }), StartsWith("size:"));
}

TEST_CASE("the step the quality control chooses obeys the same smallest step and sample budget",
          "[engine][parameters][step][quality]") {
  // A slab 64 x 64 mm and 8 um thick: 1/16 of its smallest spacing (the finest step the quality
  // control tries) would take 3.6e5 samples across its 90 mm diagonal, beyond the budget of 2^18.
  Grid g;
  g.dims = {64, 64, 2};
  g.spacingMm = {1, 1, 0.004};
  auto volume = std::make_shared<Volume>(g, VoxelType::F32);
  std::uint32_t state = 12345;
  for (float& x : volume->voxels<float>()) {
    state = state * 1664525u + 1013904223u;
    x = float(state >> 8) / float(1 << 24);
  }
  const std::shared_ptr<const Volume> v = volume;
  // A steep, opaque function: no step the budget allows reaches 80 dB on this noise.
  const TransferFunction steep({{0, {1, 0.5, 0.2}}, {1, {0.2, 0.5, 1}}},
                               {{0.4, 0}, {0.45, 1}, {0.55, 1}, {0.6, 0}}, 0.001);
  const Scene scene = Scene::single(v, steep);
  const double floorMm = smallestStepMm(g);
  REQUIRE(floorMm > minComponent(g.spacingMm) / 16);  // the budget, not the ladder, is the limit here
  RenderSettings s;
  s.qualityDb = 80;
  const SamplingChoice look = chooseSampling(scene, s);
  INFO("look: step " << look.stepMm << " mm, floor " << floorMm << " mm, predicted " << look.predictedPsnrDb << " dB");
  CHECK(look.chosen);
  CHECK(look.belowTarget);  // it would have gone finer ...
  CHECK(look.stepMm >= floorMm);  // ... but stops at the bound
  const Camera cam = Camera::orbit(g, 30, 60, 1.2);
  const SamplingChoice view = chooseSampling(scene, s, cam, {32, 32});
  CHECK(view.stepMm >= floorMm);
  Engine engine(scene, EngineOptions{1});
  FrameRequest r;
  r.scene = scene;
  r.camera = cam;
  r.settings = s;
  r.size = {32, 32};
  r.refinement = Refinement::fromLevels(1);
  RenderHandle h = engine.render(r, std::make_shared<ImageAssembler>(r.size, r.refinement));
  h.wait();
  CHECK(h.stats().stepMm >= floorMm);
  CHECK(h.stats().samples <= std::uint64_t(32 * 32 * kMaxSamplesPerPixel));
}

TEST_CASE("window/level in composite shifts and scales the transfer function's value axis",
          "[engine][parameters][window]") {
  const auto v = std::make_shared<const Volume>(makeSheppLogan(32));
  const TransferFunction tf = presetTransferFunction("ct-soft-tissue", v->range(), guessHuOffset(*v));
  const Camera cam = Camera::orbit(v->grid(), 20, 10, 1.2);
  RenderSettings s;
  const ImageSize size{24, 24};
  const Image plain = render(Scene::single(v, tf), cam, s, size);
  // The window equal to the data range is the identity, bit for bit.
  s.window = v->range();
  CHECK(bitEqual(render(Scene::single(v, tf), cam, s, size), plain));
  // A window is the same as the function remapped by hand: range.lo -> window.lo, range.hi -> window.hi.
  const ValueRange r = v->range(), w{r.lo + 0.25 * (r.hi - r.lo), r.lo + 0.75 * (r.hi - r.lo)};
  s.window = w;
  const Image windowed = render(Scene::single(v, tf), cam, s, size);
  CHECK_FALSE(bitEqual(windowed, plain));
  std::vector<ColourPoint> c = tf.colourPoints();
  std::vector<OpacityPoint> o = tf.opacityPoints();
  const double k = (w.hi - w.lo) / (r.hi - r.lo);
  for (auto& p : c) p.value = w.lo + (p.value - r.lo) * k;
  for (auto& p : o) p.value = w.lo + (p.value - r.lo) * k;
  RenderSettings unwindowed;
  CHECK(bitEqual(windowed, render(Scene::single(v, TransferFunction(c, o, tf.unitLengthMm())), cam, unwindowed, size)));
  // The reference renderer classifies through the same window.
  const Image ref = renderReference(Scene::single(v, tf), cam, s, size);
  const Image refByHand = renderReference(Scene::single(v, TransferFunction(c, o, tf.unitLengthMm())), cam, unwindowed, size);
  CHECK(bitEqual(ref, refByHand));
}

TEST_CASE("makeFrameRequest builds the camera, the transfer function and the iso default", "[engine][parameters]") {
  const auto v = std::make_shared<const Volume>(makeSheppLogan(32));
  FrameParameters p;
  applyParameters(json(R"({"mode": "iso"})"), p);
  FrameRequest r = makeFrameRequest(p, Scene::single(v));
  CHECK(r.settings.isoValue == 0.5 * (v->range().lo + v->range().hi));
  CHECK(r.scene.primary().transferFunction.name == defaultTransferFunction(*v).name);
  applyParameters(json(R"({"tf": "ct-glass", "huOffset": 24})", ParameterRequest::TransferFunction), p);
  r = makeFrameRequest(p, Scene::single(v));
  CHECK(r.scene.primary().transferFunction.colourPoints().front().value ==
        presetTransferFunction("ct-glass", v->range(), 24).colourPoints().front().value);
  applyParameters(json(R"({"eye": [0, 0, 0], "lookAt": [0, 0, 0]})", ParameterRequest::Camera), p);
  CHECK_THAT(errorOf([&] { makeFrameRequest(p, Scene::single(v)); }), StartsWith("eye:") && Contains("coincide"));
}
