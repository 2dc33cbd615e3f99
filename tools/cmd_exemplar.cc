// `graspforge exemplar`: one grasp per object from grasps.json by its category rule.
#include <algorithm>
#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "core/stored_path.h"
#include "exemplar/exemplar.h"
#include "gripper/gripper.h"
#include "io/grasp_file.h"
#include "io/mesh_io.h"
#include "io/sim_file.h"
#include "with_mesh_load.h"

namespace fs = std::filesystem;

namespace gf::cli {
namespace {

struct ExemplarFlags {
  std::string grasps, category, out, mesh, gripper, sim;
};

// A category named on the command line is a shipped config: recorded as its place in graspforge's
// configs/, which does not depend on where either the source tree or the output lies.
std::string CategoryFileEntry(const std::string& category, const fs::path& rule_file, const fs::path& out) {
  if (rule_file.empty()) return "";
  std::error_code ec;
  if (fs::is_regular_file(category, ec)) return PathRelativeToHolder(rule_file, out);
  return "configs/categories/" + rule_file.filename().string();
}

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto f = std::make_shared<ExemplarFlags>();
  app->add_option("--grasps", f->grasps, "grasps.json from `graspforge grasps`")->required();
  app->add_option("--category", f->category,
                  "category: configs/categories/<name>.yaml (box, shoe, mug...), a YAML file, or a rule "
                  "name (box, max_quality)")
      ->required();
  app->add_option("--out", f->out, "output exemplar.json")->required();
  app->add_option("--sim", f->sim,
                  "sim.json of these grasps (`graspforge sim`): choose only among the grasps that lifted in physics");
  app->add_option("--mesh", f->mesh, "object mesh, for the object's bounds (default: grasps.json's object_info)");
  app->add_option("--gripper", f->gripper,
                  "gripper name or YAML file the grasps were planned for (checked against grasps.json; names it "
                  "when grasps.json does not) [default: grasps.json's]");
  const auto infos = DescribeOptions(WithMeshLoad<CategoryRule>{});
  AddCommonFlags(app, common);
  AddOptionFlag(app, common, "--scale", "mesh.scale", infos);
  AddOptionFlag(app, common, "--up", "mesh.up", infos);
  DescribeOptionsInHelp(app, infos);
  return [=]() -> int {
    // The category's rule, then --config/--set over it: exemplar.options.yaml regenerates the choice.
    WithMeshLoad<CategoryRule> opts;
    fs::path rule_file;
    opts.stage = LoadCategoryRule(f->category, &rule_file);
    ResolveOptions(*common, &opts);
    if (auto why = opts.Check(); !why.empty()) throw UsageError(why);
    const CategoryRule& rule = opts.stage;
    const GraspFile grasps = ReadGraspFile(f->grasps);
    ExemplarObject object = ExemplarObjectFromGraspFile(grasps);
    if (!f->mesh.empty()) {
      const TriMesh mesh = LoadMesh(f->mesh, opts.mesh);
      object.bounds = mesh.Bounds();
      object.vertices = mesh.V;
      object.known = true;
    }
    if (grasps.grasps.empty()) throw InputError(f->grasps, "holds no grasps");
    // A grasp that slipped in physics gives labels that slip, however well it meets the rule.
    std::vector<bool> lifted;
    if (!f->sim.empty()) {
      for (const auto& r : ReadSimFile(f->sim, grasps.grasps.size()).results) lifted.push_back(r.success);
      if (std::find(lifted.begin(), lifted.end(), true) == lifted.end())
        throw InputError(f->sim, "none of the " + std::to_string(lifted.size()) +
                                     " grasps lifted in physics: no exemplar to choose");
    }
    const ExemplarChoice choice = ChooseExemplar(grasps.grasps, rule, object, lifted);
    const fs::path out(f->out);
    ExemplarFile e;
    e.rule = choice.rule;
    e.object = grasps.object;
    e.gripper = AgreeingGripperName(f->gripper, grasps.gripper, f->grasps);
    e.grasp = grasps.grasps[choice.index];
    e.extra["category"] = f->category;
    e.extra["category_file"] = CategoryFileEntry(f->category, rule_file, out);
    e.extra["requested_rule"] = NameOf(kExemplarRuleNames, rule.rule);
    e.extra["fallback"] = choice.fallback;
    e.extra["index"] = choice.index;
    e.extra["figures"] = choice.details;
    e.extra["grasps_file"] = PathRelativeToHolder(f->grasps, out);
    if (!f->sim.empty()) e.extra["sim_file"] = PathRelativeToHolder(f->sim, out);
    // The options first: exemplar.json is the recipe's file target, so it appears last.
    WriteResolvedOptions(out.parent_path().empty() ? fs::path(".") : out.parent_path(), "exemplar",
                         OptionsToYaml(opts), *common);
    WriteExemplarFile(out, e);
    const auto& t = e.grasp.T_obj_grasp.translation();
    std::printf("exemplar: rule %s%s chose grasp %zu of %zu at [%.4f %.4f %.4f] width %.1f mm -> %s\n",
                choice.rule.c_str(), choice.fallback ? " (fallback)" : "", choice.index, grasps.grasps.size(),
                t.x(), t.y(), t.z(), e.grasp.width_m * 1000, f->out.c_str());
    return 0;
  };
}

}  // namespace
GF_REGISTER_COMMAND("exemplar", "choose one exemplar grasp per object by its category rule", Setup);
}  // namespace gf::cli
