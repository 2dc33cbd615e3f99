// Every options struct of every stage: its defaults are valid, it survives the YAML round trip that
// `<stage>.options.yaml` relies on, and each range or choice stated in its Serialize is enforced by its
// Check (or by the reader, for choices), so that a range written once is a range checked.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "core/config_files.h"
#include "core/error.h"
#include "core/options.h"
#include "fuse/fuse.h"
#include "exemplar/exemplar.h"
#include "grasps/grasps.h"
#include "gripper/gripper.h"
#include "interop/acronym.h"
#include "io/mesh_io.h"
#include "labels/labels.h"
#include "mesh/mesh.h"
#include "objects/objects.h"
#include "render/render.h"
#include "report/report.h"
#include "evaluate/evaluate.h"
#include "runtime/runtime.h"
#include "segment/segment.h"
#include "sim/sim.h"
#include "sim/validate_labels.h"

namespace fs = std::filesystem;
using namespace gf;

namespace {

std::string YamlNumber(double x) {
  if (std::isnan(x)) return ".nan";
  if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
  std::ostringstream s;
  s.precision(17);
  s << x;
  return s.str();
}

// A value just outside `r` on one side (nullopt when the range has no finite bound).
std::vector<double> OutsideValues(const Range& r, bool integral) {
  std::vector<double> out{std::nan("")};
  const double step = integral ? 1.0 : std::max(1e-6, 1e-3 * std::max(std::abs(r.lo), std::abs(r.hi)));
  if (std::isfinite(r.lo)) out.push_back(r.lo_open ? r.lo : r.lo - step);
  if (std::isfinite(r.hi)) out.push_back(r.hi_open ? r.hi : r.hi + step);
  if (!std::isfinite(r.lo) && !std::isfinite(r.hi) && (r.lo_open || r.hi_open))
    out.push_back(std::numeric_limits<double>::infinity());
  return out;
}

std::string AsYaml(const OptionInfo& info, double x) {
  const std::string n = YamlNumber(x);
  if (info.type == "list of floats") return "[" + n + "]";
  if (info.type == "[x, y, z]") return "[" + n + ", " + n + ", " + n + "]";
  return n;
}

// Checks the contract for one valid instance `valid` of an options struct.
template <class T>
void ExpectRangesEnforced(const T& valid, const std::string& name) {
  SCOPED_TRACE(name);
  ASSERT_EQ(valid.Check(), "") << name << "'s defaults must be valid";

  // The resolved options file reads back to the same options.
  T back = valid;
  ReadOptionsYamlText(OptionsToYaml(valid), name + ".options.yaml", &back);
  EXPECT_EQ(OptionsToYaml(back), OptionsToYaml(valid));

  int ranged = 0;
  for (const auto& info : DescribeOptions(valid)) {
    if (!info.choices.empty()) {
      T o = valid;
      EXPECT_THROW(ApplyOptionOverrides({{info.key, "no-such-choice"}}, &o), UsageError) << info.key;
      continue;
    }
    const bool integral = info.type == "int" || info.type == "uint";
    const bool numeric = integral || info.type == "float" || info.type == "list of floats" ||
                         info.type == "[x, y, z]";
    if (!numeric) continue;
    for (double x : OutsideValues(info.range, integral)) {
      if (integral && !std::isfinite(x)) continue;  // YAML has no integer NaN
      if (info.type == "uint" && x < 0) continue;   // not representable
      T o = valid;
      ApplyOptionOverrides({{info.key, AsYaml(info, x)}}, &o);
      const std::string why = o.Check();
      EXPECT_NE(why.find(info.key.substr(info.key.rfind('.') + 1)), std::string::npos)
          << info.key << " = " << AsYaml(info, x) << " was accepted or reported as '" << why << "'";
      ++ranged;
    }
  }
  EXPECT_GT(ranged, 0) << name << " states no range at all";
}

}  // namespace

TEST(Options, EveryStagesDefaultsAreValidAndEveryRangeIsChecked) {
  ExpectRangesEnforced(GraspPlanOptions{}, "grasps");
  ExpectRangesEnforced(SnapOptions{}, "snap");
  ExpectRangesEnforced(AlignOptions{}, "align");
  ExpectRangesEnforced(GpdOptions{}, "gpd");
  ExpectRangesEnforced(InferOptions{}, "infer");
  ExpectRangesEnforced(EvaluateOptions{}, "evaluate");
  ExpectRangesEnforced(MeshOptions{}, "mesh");
  ExpectRangesEnforced(FuseOptions{}, "fuse");
  ExpectRangesEnforced(LabelsOptions{}, "labels");
  ExpectRangesEnforced(ValidateLabelsOptions{}, "validate-labels");
  ExpectRangesEnforced(SimOptions{}, "sim");
  ExpectRangesEnforced(SegmentOptions{}, "segment");
  ExpectRangesEnforced(MeshLoadOptions{}, "mesh load");
  ExpectRangesEnforced(RenderOptions{}, "render");
  ExpectRangesEnforced(AcronymExportOptions{}, "export acronym");
  ExpectRangesEnforced(ReportOptions{}, "report");
  EXPECT_EQ(ObjectsOptions{}.Check(), "");
}

TEST(Options, EveryShippedConfigIsValidAndItsRangesAreChecked) {
  for (const auto& entry : fs::directory_iterator(fs::path(GF_SOURCE_DIR) / "configs/rigs"))
    ExpectRangesEnforced(LoadRig(entry.path()), entry.path().string());
  for (const auto& entry : fs::directory_iterator(fs::path(GF_SOURCE_DIR) / "configs/grippers"))
    ExpectRangesEnforced(LoadGripper(entry.path()), entry.path().string());
  for (const auto& entry : fs::directory_iterator(fs::path(GF_SOURCE_DIR) / "configs/categories"))
    ExpectRangesEnforced(LoadCategoryRule(entry.path().string()), entry.path().string());
}
