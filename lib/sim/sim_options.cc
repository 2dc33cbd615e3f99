#include <cmath>

#include "sim/sim.h"

namespace gf {

void SimObjectOptions::Serialize(OptionsVisitor* v) {
  v->Visit("mass_kg", &mass_kg, "object mass (kg); 0 = density x mesh volume");
  v->Visit("density_kg_m3", &density_kg_m3, "density (kg/m^3) used when mass_kg is 0, > 0");
  v->Visit("collision", &collision,
           "object collision shape: auto (convex hull if nearly convex, else voxel), convex, voxel, hacd, gimpact");
  v->Visit("voxel_m", &voxel_m, "voxel edge for collision voxel (m); 0 = min(3 mm, largest extent / 40); keep below the thinnest wall");
  v->Visit("convexity_threshold", &convexity_threshold,
           "auto picks convex when volume(mesh)/volume(hull) >= this, in (0, 1]");
  v->Visit("decimate_faces", &decimate_faces, "HACD runs on a copy decimated to about this many faces, >= 100");
  v->Visit("hacd_concavity_m", &hacd_concavity_m, "HACD concavity tolerance (m), > 0");
  v->Visit("hacd_max_parts", &hacd_max_parts, "most convex parts from HACD, >= 1");
  v->Visit("hull_max_vertices", &hull_max_vertices, "most vertices per convex part, >= 8");
}

std::string SimObjectOptions::Check() const {
  if (!(mass_kg >= 0 && std::isfinite(mass_kg))) return "object.mass_kg must be >= 0";
  if (!(density_kg_m3 > 0 && std::isfinite(density_kg_m3))) return "object.density_kg_m3 must be > 0";
  if (collision != "auto" && collision != "convex" && collision != "voxel" && collision != "hacd" &&
      collision != "gimpact")
    return "object.collision must be auto, convex, voxel, hacd or gimpact (got '" + collision + "')";
  if (!(voxel_m >= 0 && std::isfinite(voxel_m))) return "object.voxel_m must be >= 0";
  if (!(convexity_threshold > 0 && convexity_threshold <= 1)) return "object.convexity_threshold must be in (0, 1]";
  if (decimate_faces < 100) return "object.decimate_faces must be >= 100";
  if (!(hacd_concavity_m > 0)) return "object.hacd_concavity_m must be > 0";
  if (hacd_max_parts < 1) return "object.hacd_max_parts must be >= 1";
  if (hull_max_vertices < 8) return "object.hull_max_vertices must be >= 8";
  return {};
}

void SimOptions::Serialize(OptionsVisitor* v) {
  v->Visit("object", &object, "how the object's mesh becomes a rigid body");
  v->Visit("force_n", &force_n, "grip force (N); 0 = the gripper file's force_default_n");
  v->Visit("time_step_s", &time_step_s, "fixed physics step (s), in (0, 0.02]");
  v->Visit("solver_iterations", &solver_iterations, "solver iterations per step, >= 1");
  v->Visit("margin_m", &margin_m, "convex collision margin of the object's shapes (m), in [0, 0.01)");
  v->Visit("object_friction", &object_friction, "friction coefficient of the object's surface, >= 0");
  v->Visit("table_friction", &table_friction, "friction coefficient of the table, >= 0");
  v->Visit("pad_torsion_m", &pad_torsion_m,
           "soft-finger torsional friction radius of the pads (m): twist resisted up to this x mu x normal force, >= 0");
  v->Visit("approach_m", &approach_m, "pre-grasp distance back along the approach axis (m), >= 0");
  v->Visit("approach_speed_m_s", &approach_speed_m_s, "approach speed (m/s), > 0");
  v->Visit("close_time_s", &close_time_s, "time for the pads to close and settle (s), > 0");
  v->Visit("lift_m", &lift_m, "lift height (m), > 0");
  v->Visit("lift_speed_m_s", &lift_speed_m_s, "lift speed (m/s), > 0");
  v->Visit("shake", &shake, "shake after lifting (ACRONYM-style)");
  v->Visit("shake_amplitude_m", &shake_amplitude_m, "translational shake amplitude (m), >= 0");
  v->Visit("shake_angle_deg", &shake_angle_deg, "rotational shake amplitude (deg), >= 0");
  v->Visit("shake_frequency_hz", &shake_frequency_hz, "shake frequency (Hz), > 0");
  v->Visit("shake_time_s", &shake_time_s, "shake duration (s), >= 0");
  v->Visit("hold_time_s", &hold_time_s, "hold after lifting (s), >= 0");
  v->Visit("pose_noise_m", &pose_noise_m, "per-trial gripper position noise, sigma (m), >= 0");
  v->Visit("pose_noise_deg", &pose_noise_deg, "per-trial gripper rotation noise, sigma (deg), >= 0");
  v->Visit("min_lift_fraction", &min_lift_fraction, "success needs the object to rise this fraction of lift_m, in (0, 1]");
  v->Visit("max_slip_m", &max_slip_m, "success needs less slip than this relative to the tool (m), > 0");
  v->Visit("approach_penetration_m", &approach_penetration_m,
           "gripper penetration during the approach that counts as a collision (m), > 0");
}

std::string SimOptions::Check() const {
  if (auto why = object.Check(); !why.empty()) return why;
  auto pos = [](double x) { return std::isfinite(x) && x > 0; };
  auto nonneg = [](double x) { return std::isfinite(x) && x >= 0; };
  if (!nonneg(force_n)) return "force_n must be >= 0";
  if (!(pos(time_step_s) && time_step_s <= 0.02)) return "time_step_s must be in (0, 0.02]";
  if (solver_iterations < 1) return "solver_iterations must be >= 1";
  if (!(nonneg(margin_m) && margin_m < 0.01)) return "margin_m must be in [0, 0.01)";
  if (!nonneg(object_friction) || !nonneg(table_friction)) return "frictions must be >= 0";
  if (!nonneg(approach_m)) return "approach_m must be >= 0";
  if (!(nonneg(pad_torsion_m) && pad_torsion_m < 0.05)) return "pad_torsion_m must be in [0, 0.05)";
  if (!pos(approach_speed_m_s) || !pos(lift_speed_m_s)) return "speeds must be > 0";
  if (!pos(close_time_s)) return "close_time_s must be > 0";
  if (!pos(lift_m)) return "lift_m must be > 0";
  if (!nonneg(shake_amplitude_m) || !nonneg(shake_angle_deg) || !nonneg(shake_time_s))
    return "shake amplitudes and time must be >= 0";
  if (!pos(shake_frequency_hz)) return "shake_frequency_hz must be > 0";
  if (!nonneg(hold_time_s)) return "hold_time_s must be >= 0";
  if (!nonneg(pose_noise_m) || !nonneg(pose_noise_deg)) return "pose noise must be >= 0";
  if (!(min_lift_fraction > 0 && min_lift_fraction <= 1)) return "min_lift_fraction must be in (0, 1]";
  if (!pos(max_slip_m)) return "max_slip_m must be > 0";
  if (!pos(approach_penetration_m)) return "approach_penetration_m must be > 0";
  return {};
}

}  // namespace gf
