// graspforge report --dataset D --out D/report: a static HTML page of a dataset with its images.
#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "report/report.h"

namespace gf::cli {
namespace {

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto dataset = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  app->add_option("--dataset", *dataset, "a recipe's OUT folder (<object>/..., dataset/, evaluate/)")->required();
  app->add_option("--out", *out, "folder to write (index.html, images/; replaced only when complete)")->required();
  const auto infos = DescribeOptions(ReportOptions{});
  AddCommonFlags(app, common);
  AddOptionFlag(app, common, "--evaluate", "evaluate", infos);
  DescribeOptionsInHelp(app, infos);
  return [=]() -> int {
    ReportOptions opts;
    ResolveOptions(*common, &opts);
    if (auto why = opts.Check(); !why.empty()) throw UsageError(why);
    const ReportResult r = WriteDatasetReport(*dataset, *out, opts, common->threads, MakeProgressBar(common->quiet));
    WriteResolvedOptions(*out, "report", OptionsToYaml(opts), *common);
    std::printf("report: %zu objects, %zu images%s%s -> %s\n", r.objects, r.images,
                r.has_dataset ? ", dataset tables" : "", r.has_evaluation ? ", Table III" : "", r.index.c_str());
    return 0;
  };
}

}  // namespace
GF_REGISTER_COMMAND("report", "a static HTML page of a dataset: captures, meshes, grasps, labels, Table III", Setup);
}  // namespace gf::cli
