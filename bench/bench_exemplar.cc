// The exemplar in the region its category intends (issue 15), on the recipes' own families: the 12
// mugs of datasets/mugs, the 25 shoes of datasets/shoes and the five boxes of datasets/ycb-boxes,
// each planned as its recipe plans it (the planner's defaults, GRASP_COUNT grasps, SEED 1) on the
// object's true mesh, the rule's regions planned where they hold no planned grasp (grasps
// --category), then chosen by the category rule and judged from the object's own geometry
// (testing::IntendedRegionMiss). The choice among the planned grasps alone (before target-seeded
// planning) is printed beside it. Target: >= 95% in the intended region per family.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "bench.h"
#include "core/error.h"
#include "testing/exemplar_regions.h"

namespace fs = std::filesystem;

namespace gf::bench {
namespace {

struct Family {
  const char* recipe;
  int grasp_count;  ///< the recipe's GRASP_COUNT
};

bool RunExemplarRegions(const BenchContext& c) {
  const GripperModel gripper = LoadGripper(FindGripperFile("robotiq_2f85"));
  const int threads = c.threads > 0 ? c.threads : 2;
  bool ok = true;
  for (const Family& family : {Family{"mugs", 60}, Family{"shoes", 60}, Family{"ycb-boxes", 50}}) {
    GraspPlanOptions options;
    options.count = family.grasp_count;
    size_t n = 0, in_region = 0, before = 0, seeded_objects = 0, chose_seeded = 0;
    std::vector<double> distances;
    const auto t0 = std::chrono::steady_clock::now();
    for (const ObjectSpec& spec : LoadObjectSpecs(SourceDir() / "datasets" / family.recipe / "objects.yaml")) {
      const int count = c.quick ? std::min(spec.count, 3) : spec.count;
      for (int i = 0; i < count; ++i) {
        const GeneratedObject o = MakeObject(spec, 1, i);
        testing::ExemplarOnObject planned_only, r;
        try {
          r = testing::ChooseExemplarOn(o, gripper, options, 1, threads, &planned_only);
        } catch (const WorkError& e) {
          // The grasps stage fails on such an object: no exemplar, a miss either way.
          r.miss = planned_only.miss = std::string("no grasp planned (") + e.what() + ")";
        }
        ++n;
        in_region += r.miss.empty();
        before += planned_only.miss.empty();
        seeded_objects += r.seeded > 0;
        chose_seeded += r.chose_seeded;
        if (std::isfinite(r.distance_m)) distances.push_back(r.distance_m);
        std::printf("  %-16s %-26s %s%s (before: %s)\n", o.name.c_str(), r.region.c_str(),
                    r.miss.empty() ? "in the intended region" : r.miss.c_str(),
                    r.chose_seeded ? ", a target-seeded grasp" : "",
                    planned_only.miss.empty() ? "in the region" : planned_only.miss.c_str());
      }
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string name = family.recipe;
    ok &= ReportFigure(name + ": exemplars in the intended region", 100.0 * in_region / n, "%", ">=", 95);
    ReportFigure(name + ": in the region / objects", double(in_region), "of " + std::to_string(n));
    ReportFigure(name + ": in the region choosing among planned grasps only", double(before), "of " + std::to_string(n));
    ReportFigure(name + ": objects whose rule regions were planned (none planned there)", double(seeded_objects), "objects");
    ReportFigure(name + ": exemplars that are target-seeded grasps", double(chose_seeded), "objects");
    if (!distances.empty()) {
      std::sort(distances.begin(), distances.end());
      ReportFigure(name + ": median distance from the rule's target", 1000 * distances[distances.size() / 2], "mm");
      ReportFigure(name + ": largest distance from the rule's target", 1000 * distances.back(), "mm");
    }
    ReportFigure(name + ": seconds (plan, seed, choose)", seconds, "s");
  }
  return ok;
}

GF_REGISTER_BENCH("exemplar",
                  "exemplar in the intended region: 12 mugs, 25 shoes, 5 YCB boxes as the recipes plan them (>= 95%)",
                  RunExemplarRegions);

}  // namespace
}  // namespace gf::bench
