// `tilecast diff A B`: how far one image is from another (e.g. a fast render from the reference).
#include <cmath>
#include <cstdio>
#include <memory>

#include "cli_common.hpp"
#include "diff_command.hpp"

namespace tilecast::cli {

namespace {

struct DiffOptions {
  std::string a, b, heatMap;
  double threshold = 1.0 / 255.0;
};

void run(const DiffOptions& o) {
  if (!(o.threshold >= 0)) throw UsageError("--threshold: expected a non-negative number");
  Image a = readImage(o.a), b = readImage(o.b);
  ImageDifference d;
  try {
    d = compareImages(a, b, o.threshold);
  } catch (const std::invalid_argument& e) {
    throw UsageError(o.a + " and " + o.b + ": " + e.what());
  }
  if (!o.heatMap.empty()) writeImage(d.heatMap, o.heatMap);
  printJson({{"rmse", d.rmse},
             {"psnr_db", std::isinf(d.psnrDb) ? nlohmann::ordered_json() : nlohmann::ordered_json(d.psnrDb)},  // identical: null
             {"max_abs_error", d.maxAbsError},
             {"threshold", d.threshold},
             {"fraction_over", d.fractionOver},
             {"width", a.width},
             {"height", a.height},
             {"identical", d.rmse == 0}});
}

}  // namespace

void addDiffCommand(CLI::App& app) {
  auto o = std::make_shared<DiffOptions>();
  CLI::App* cmd = app.add_subcommand("diff", "Compare two images: RMSE, PSNR, maximum error, error heat map");
  cmd->add_option("A", o->a, "First image (any format OpenImageIO reads; EXR keeps float precision)")->required();
  cmd->add_option("B", o->b, "Second image, same size")->required();
  cmd->add_option("--threshold", o->threshold, "Count pixels whose largest channel error exceeds this")
      ->capture_default_str();
  cmd->add_option("--heatmap", o->heatMap, "Write the error heat map to this image");
  cmd->callback([o] { run(*o); });
}

}  // namespace tilecast::cli
