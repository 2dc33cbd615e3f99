// One trial's Bullet world (internal to lib/sim): the table, the object as a dynamic body, and the
// gripper, a kinematic palm with two finger bodies on powered prismatic joints (see sim.h for the
// model). The trial's phases (trial.cc) drive it through TrialScene.
#pragma once

#include <btBulletDynamicsCommon.h>

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "gripper/gripper.h"
#include "sim/sim.h"

namespace gf::sim_internal {

/// Finger motor target (m/s, > 0 closes) while the gripper is open: the pads are driven outward,
/// onto their open stops (the sliders' lower limits), so that they stay open as the palm moves.
constexpr double kOpenFingerSpeed_m_s = -0.2;
/// Finger motor target (m/s) from closing to the end of the trial: the top of the Robotiq 2F-85's
/// closing-speed range (20-150 mm/s). Once the pads stop on the object the motor stays short of its
/// target and pushes with its whole force limit, the grip force.
constexpr double kCloseFingerSpeed_m_s = 0.15;

/// The Bullet objects of one trial, owned together and torn down in the order Bullet needs.
struct BulletWorld {
  std::unique_ptr<btDefaultCollisionConfiguration> config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<btDiscreteDynamicsWorld> world;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMotionState>> motions;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  std::vector<std::unique_ptr<btTypedConstraint>> constraints;
  // The triangles a GImpact shape points into.
  std::unique_ptr<btTriangleIndexVertexArray> gimpact_mesh;
  std::vector<int> gimpact_indices;
  std::vector<btScalar> gimpact_vertices;

  BulletWorld() = default;
  BulletWorld(const BulletWorld&) = delete;
  BulletWorld& operator=(const BulletWorld&) = delete;
  ~BulletWorld();

  /// Adds a body at T_world_body (never deactivated: a sleeping object would not feel the pads).
  btRigidBody* AddBody(btCollisionShape* shape, double mass, const btVector3& inertia, const btTransform& T_world_body,
                       double friction, int flags = 0);
  /// Takes ownership of `shape` and returns it.
  btCollisionShape* Own(std::unique_ptr<btCollisionShape> shape);
};

/// The table, object and gripper of one trial, and the controls and sensing its phases use.
class TrialScene {
 public:
  TrialScene(const SimObject& object, const GripperModel& gripper, const SimOptions& options);
  TrialScene(const TrialScene&) = delete;
  TrialScene& operator=(const TrialScene&) = delete;

  /// The world with gravity along -z, the table's top face at z = 0, the object at T_world_obj and
  /// the open gripper's tool frame at T_world_tool.
  void Build(const Eigen::Isometry3d& T_world_obj, const Eigen::Isometry3d& T_world_tool);

  /// Moves the kinematic palm (the tool frame) to T_world_tool for the next step.
  void SetPalm(const Eigen::Isometry3d& T_world_tool);
  /// Drives both pads at `speed` (m/s, > 0 closes), coupled so that they stay symmetric about the
  /// palm like the real linkage (a pad that touches first pushes the object until the other touches).
  void DriveFingers(double speed);
  /// Adds the pads' soft-finger torsional friction; call once the pads hold the object.
  void AddPadTorsion();
  void Step();

  /// The pads' opening (m).
  double Opening();
  /// The tool frame (the palm's pose).
  Eigen::Isometry3d T_world_tool() const;
  /// The object's centre of mass (world).
  Eigen::Vector3d ObjectCentre() const;
  /// Whether the object moves slower than max_speed (m/s) and turns slower than max_spin (rad/s).
  bool ObjectAtRest(double max_speed, double max_spin) const;
  /// Whether pad k (0: side -1, 1: side +1) has a contact point with the object closer than
  /// `distance` (m).
  bool PadTouches(int k, double distance);
  /// Both pads touch the object.
  bool Held();
  /// Deepest penetration of any gripper body into the object or the table (m; < 0 when apart).
  double GripperPenetration();

 private:
  void CreateDynamicsWorld();
  void AddTable();
  void AddObject(const Eigen::Isometry3d& T_world_obj);
  void AddGripper(const Eigen::Isometry3d& T_world_tool);
  double Travel(int k);

  const SimObject& object_;
  const GripperModel& gripper_;
  const SimOptions& options_;
  BulletWorld w_;
  btRigidBody* table_ = nullptr;
  btRigidBody* body_ = nullptr;  // the object, its frame at the centre of mass on the principal axes
  btRigidBody* palm_ = nullptr;  // its frame is the tool frame
  btRigidBody* finger_[2] = {nullptr, nullptr};  // side -1, +1; each frame is its pad's
  btSliderConstraint* slider_[2] = {nullptr, nullptr};
  double force_n_ = 0;
  double travel_max_m_ = 0;  // each pad's travel from fully open to fully closed
};

}  // namespace gf::sim_internal
