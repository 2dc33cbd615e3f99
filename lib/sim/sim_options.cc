#include <cmath>

#include "sim/sim.h"

namespace gf {

void SimObjectOptions::Serialize(OptionsVisitor* v) {
  v->Visit("mass_kg", &mass_kg, "object mass (kg); 0 = density x mesh volume", AtLeast(0));
  v->Visit("density_kg_m3", &density_kg_m3, "density (kg/m^3) used when mass_kg is 0", Above(0));
  v->VisitEnum("collision", &collision,
               "object collision shape: auto (convex hull if nearly convex, else voxel), convex, voxel, hacd, gimpact",
               kObjectCollisionNames);
  v->Visit("voxel_m", &voxel_m, "voxel edge for collision voxel (m); 0 = min(3 mm, largest extent / 40); keep below the thinnest wall",
           AtLeast(0));
  v->Visit("convexity_threshold", &convexity_threshold,
           "auto picks convex when volume(mesh)/volume(hull) >= this", InRangeAbove(0, 1));
  v->Visit("decimate_faces", &decimate_faces, "HACD runs on a copy decimated to about this many faces", AtLeast(100));
  v->Visit("hacd_concavity_m", &hacd_concavity_m, "HACD concavity tolerance (m)", Above(0));
  v->Visit("hacd_max_parts", &hacd_max_parts, "most convex parts from HACD", AtLeast(1));
  v->Visit("hull_max_vertices", &hull_max_vertices, "most vertices per convex part", AtLeast(8));
}

std::string SimObjectOptions::Check() const { return CheckOptionRanges(*this); }

void SimOptions::Serialize(OptionsVisitor* v) {
  v->Visit("object", &object, "how the object's mesh becomes a rigid body");
  v->Visit("force_n", &force_n, "grip force (N); 0 = the gripper file's force_default_n", AtLeast(0));
  v->Visit("time_step_s", &time_step_s, "fixed physics step (s)", InRangeAbove(0, 0.02));
  v->Visit("solver_iterations", &solver_iterations, "solver iterations per step", AtLeast(1));
  v->Visit("margin_m", &margin_m, "convex collision margin of the object's shapes (m)", InRangeBelow(0, 0.01));
  v->Visit("object_friction", &object_friction, "friction coefficient of the object's surface", AtLeast(0));
  v->Visit("table_friction", &table_friction, "friction coefficient of the table", AtLeast(0));
  v->Visit("pad_torsion_m", &pad_torsion_m,
           "soft-finger torsional friction radius of the pads (m): twist resisted up to this x mu x normal force; 0 = none",
           InRangeBelow(0, 0.05));
  v->Visit("approach_m", &approach_m, "pre-grasp distance back along the approach axis (m)", AtLeast(0));
  v->Visit("approach_speed_m_s", &approach_speed_m_s, "approach speed (m/s)", Above(0));
  v->Visit("close_time_s", &close_time_s, "time for the pads to close and settle (s)", Above(0));
  v->Visit("lift_m", &lift_m, "lift height (m)", Above(0));
  v->Visit("lift_speed_m_s", &lift_speed_m_s, "lift speed (m/s)", Above(0));
  v->Visit("shake", &shake, "shake after lifting (ACRONYM-style)");
  v->Visit("shake_amplitude_m", &shake_amplitude_m, "translational shake amplitude (m)", AtLeast(0));
  v->Visit("shake_angle_deg", &shake_angle_deg, "rotational shake amplitude (deg)", AtLeast(0));
  v->Visit("shake_frequency_hz", &shake_frequency_hz, "shake frequency (Hz)", Above(0));
  v->Visit("shake_time_s", &shake_time_s, "shake duration (s)", AtLeast(0));
  v->Visit("hold_time_s", &hold_time_s, "hold after lifting (s)", AtLeast(0));
  v->Visit("pose_noise_m", &pose_noise_m, "per-trial gripper position noise, sigma (m)", AtLeast(0));
  v->Visit("pose_noise_deg", &pose_noise_deg, "per-trial gripper rotation noise, sigma (deg)", AtLeast(0));
  v->Visit("min_lift_fraction", &min_lift_fraction, "success needs the object to rise this fraction of lift_m", InRangeAbove(0, 1));
  v->Visit("max_slip_m", &max_slip_m, "success needs less slip than this relative to the tool (m)", Above(0));
  v->Visit("approach_penetration_m", &approach_penetration_m,
           "gripper penetration during the approach that counts as a collision (m)", Above(0));
}

std::string SimOptions::Check() const { return CheckOptionRanges(*this); }

}  // namespace gf
