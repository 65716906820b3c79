#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/gbuffer.h"
#include "cmd/commands.h"
#include "measure/compare.h"

namespace aof::cmd {

namespace {
struct CompareArgs {
  std::string a;
  std::string b;
  bool json = false;
  std::optional<double> below;
};
}  // namespace

Action addCompareCommand(CLI::App& app) {
  auto args = std::make_shared<CompareArgs>();
  CLI::App* c = app.add_subcommand(
      "compare", "Error statistics of AO image A against B (e.g. an engine against truth)");
  c->add_option("a", args->a, "AO image EXR (channel AO, optional valid)")->required();
  c->add_option("b", args->b, "AO image EXR to compare against")->required();
  c->add_flag("--json", args->json,
              "Print one JSON object: mae, rmse, bias, p99, max, count, files");
  c->add_option("--below", args->below,
                "Only pixels where either image's AO is below this, e.g. 0.999");
  return [args]() {
    measure::CompareOptions o;
    if (args->below) {
      if (!std::isfinite(*args->below)) throw Error("--below must be a finite number");
      o.occludedBelow = *args->below;
    }
    o.nameA = args->a;
    o.nameB = args->b;
    const measure::ImageStats s =
        measure::compare(AoImage::read(args->a), AoImage::read(args->b), o);
    if (args->json) {
      // NaN (nothing compared) becomes null.
      const nlohmann::json j = {{"mae", s.mae},
                                {"rmse", s.rmse},
                                {"bias", s.bias},
                                {"p99", s.p99},
                                {"max", s.max},
                                {"count", s.count},
                                {"files", {args->a, args->b}}};
      std::cout << j.dump() << "\n";
    } else {
      std::printf("mae   %.6g\nrmse  %.6g\nbias  %.6g\np99   %.6g\nmax   %.6g\ncount %zu\n", s.mae,
                  s.rmse, s.bias, s.p99, s.max, s.count);
    }
    return 0;
  };
}

}  // namespace aof::cmd
