// One trial's Bullet world: construction of the table, object and gripper bodies, and the finger
// controls and contact queries of the trial's phases (world.h).
#include "sim/world.h"

#include <BulletCollision/Gimpact/btGImpactCollisionAlgorithm.h>
#include <BulletCollision/Gimpact/btGImpactShape.h>
#include <BulletDynamics/ConstraintSolver/btGeneric6DofSpring2Constraint.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "sim/bullet_convert.h"

namespace gf::sim_internal {
namespace {

constexpr double kGravity_m_s2 = 9.81;
/// The table's half extents (m): 2 m square, wider than any object or lift, and thick enough that
/// a falling object cannot tunnel through it in one step.
const btVector3 kTableHalfExtents_m(1, 1, 0.05);
/// Each finger body (link + pad), kg: of the order of a 2F-85 finger linkage (the whole gripper is
/// about 0.9 kg); its inertia matters little against the motor that drives it.
constexpr double kFingerMass_kg = 0.1;
/// Gain (1/s) of the coupling that keeps the pads symmetric: a 1 mm lead slows the leading pad and
/// speeds the other by 20 mm/s, about the linkage's stiffness at the closing speed; each pad's speed
/// stays within twice the commanded one.
constexpr double kFingerCoupling_1_s = 20.0;
/// Floor (kg m^2) of the object's principal moments, so that a flat or needle-like mesh does not give
/// the solver an infinite inverse inertia.
constexpr double kMinPrincipalMoment_kg_m2 = 1e-9;
/// A pad touches the object when one of their contact points is closer than this (m): about the
/// two bodies' collision margins (Bullet keeps manifold points up to its 2 cm breaking threshold,
/// so that a point exists says little).
constexpr double kHeldContact_m = 0.002;

/// A rotation about z by `angle` (rad), as an isometry.
Eigen::Isometry3d RotationZ(double angle) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

/// Smallest signed distance of the contact points between two bodies (+inf when none).
double MinContactDistance(btDispatcher* dispatcher, const btCollisionObject* a, const btCollisionObject* b) {
  double best = std::numeric_limits<double>::infinity();
  for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
    const btPersistentManifold* man = dispatcher->getManifoldByIndexInternal(m);
    const bool match = (man->getBody0() == a && man->getBody1() == b) || (man->getBody0() == b && man->getBody1() == a);
    if (!match) continue;
    for (int p = 0; p < man->getNumContacts(); ++p) best = std::min(best, double(man->getContactPoint(p).getDistance()));
  }
  return best;
}

// ---------------------------------------------------------------------------------------------
// The object's collision shape, in the body frame (T_body_obj maps object-frame points into it)

/// The mesh itself as a GImpact shape (its triangles owned by `w`).
btCollisionShape* GImpactShape(BulletWorld* w, const TriMesh& m, const Eigen::Isometry3d& T_body_obj, double margin) {
  w->gimpact_vertices.resize(m.num_vertices() * 3);
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) {
    const Eigen::Vector3d p = T_body_obj * m.vertex(i);
    for (int k = 0; k < 3; ++k) w->gimpact_vertices[3 * i + k] = btScalar(p[k]);
  }
  w->gimpact_indices.assign(m.F.data(), m.F.data() + m.F.size());
  // F is column-major in Eigen: rebuild row-major triangles.
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) w->gimpact_indices[3 * f + k] = m.F(f, k);
  w->gimpact_mesh = std::make_unique<btTriangleIndexVertexArray>(
      int(m.num_faces()), w->gimpact_indices.data(), 3 * sizeof(int), int(m.num_vertices()),
      w->gimpact_vertices.data(), 3 * sizeof(btScalar));
  auto shape = std::make_unique<btGImpactMeshShape>(w->gimpact_mesh.get());
  shape->setMargin(btScalar(margin));
  shape->updateBound();
  return w->Own(std::move(shape));
}

/// The voxel parts (axis-aligned in the object frame) as a compound of boxes.
btCollisionShape* VoxelBoxesShape(BulletWorld* w, const std::vector<Eigen::MatrixX3d>& parts,
                                  const Eigen::Isometry3d& T_body_obj, double margin) {
  auto compound = std::make_unique<btCompoundShape>(true, int(parts.size()));
  for (const auto& part : parts) {
    const Eigen::Vector3d lo = part.colwise().minCoeff().transpose(), hi = part.colwise().maxCoeff().transpose();
    auto b = std::make_unique<btBoxShape>(ToBt(Eigen::Vector3d(0.5 * (hi - lo))));
    b->setMargin(btScalar(std::min(margin, 0.25 * (hi - lo).minCoeff())));
    compound->addChildShape(ToBt(T_body_obj * Translate(0.5 * (lo + hi))), b.get());
    w->Own(std::move(b));
  }
  return w->Own(std::move(compound));
}

/// The convex parts as one hull, or a compound of hulls.
btCollisionShape* ConvexHullsShape(BulletWorld* w, const std::vector<Eigen::MatrixX3d>& parts,
                                   const Eigen::Isometry3d& T_body_obj, double margin) {
  auto hull_shape = [&](const Eigen::MatrixX3d& P) {
    auto hull = std::make_unique<btConvexHullShape>();
    for (Eigen::Index i = 0; i < P.rows(); ++i)
      hull->addPoint(ToBt(Eigen::Vector3d(T_body_obj * Eigen::Vector3d(P.row(i).transpose()))), false);
    hull->recalcLocalAabb();
    hull->setMargin(btScalar(margin));
    return hull;
  };
  if (parts.size() == 1) return w->Own(hull_shape(parts[0]));
  auto compound = std::make_unique<btCompoundShape>(true, int(parts.size()));
  for (const auto& part : parts) compound->addChildShape(btTransform::getIdentity(), w->Own(hull_shape(part)));
  return w->Own(std::move(compound));
}

btCollisionShape* ObjectShape(BulletWorld* w, const SimObject& object, const Eigen::Isometry3d& T_body_obj,
                              double margin) {
  if (object.collision == ObjectCollision::kGimpact) return GImpactShape(w, object.mesh, T_body_obj, margin);
  if (object.collision == ObjectCollision::kVoxel) return VoxelBoxesShape(w, object.convex_parts, T_body_obj, margin);
  return ConvexHullsShape(w, object.convex_parts, T_body_obj, margin);
}

}  // namespace

// ---------------------------------------------------------------------------------------------

BulletWorld::~BulletWorld() {
  if (!world) return;
  for (auto& c : constraints) world->removeConstraint(c.get());
  for (auto& b : bodies) world->removeRigidBody(b.get());
}

btRigidBody* BulletWorld::AddBody(btCollisionShape* shape, double mass, const btVector3& inertia,
                                  const btTransform& T_world_body, double friction, int flags) {
  motions.push_back(std::make_unique<btDefaultMotionState>(T_world_body));
  btRigidBody::btRigidBodyConstructionInfo info(btScalar(mass), motions.back().get(), shape, inertia);
  info.m_friction = btScalar(friction);
  info.m_restitution = 0;
  bodies.push_back(std::make_unique<btRigidBody>(info));
  btRigidBody* body = bodies.back().get();
  body->setCollisionFlags(body->getCollisionFlags() | flags);
  body->setActivationState(DISABLE_DEACTIVATION);
  world->addRigidBody(body);
  return body;
}

btCollisionShape* BulletWorld::Own(std::unique_ptr<btCollisionShape> shape) {
  shapes.push_back(std::move(shape));
  return shapes.back().get();
}

// ---------------------------------------------------------------------------------------------

TrialScene::TrialScene(const SimObject& object, const GripperModel& gripper, const SimOptions& options)
    : object_(object), gripper_(gripper), options_(options) {
  force_n_ = options.GripForce(gripper);
  travel_max_m_ = 0.5 * (gripper.stroke_max_m - gripper.stroke_min_m);
}

void TrialScene::Build(const Eigen::Isometry3d& T_world_obj, const Eigen::Isometry3d& T_world_tool) {
  CreateDynamicsWorld();
  AddTable();
  AddObject(T_world_obj);
  AddGripper(T_world_tool);
}

void TrialScene::CreateDynamicsWorld() {
  w_.config = std::make_unique<btDefaultCollisionConfiguration>();
  w_.dispatcher = std::make_unique<btCollisionDispatcher>(w_.config.get());
  if (object_.collision == ObjectCollision::kGimpact) btGImpactCollisionAlgorithm::registerAlgorithm(w_.dispatcher.get());
  w_.broadphase = std::make_unique<btDbvtBroadphase>();
  w_.solver = std::make_unique<btSequentialImpulseConstraintSolver>();
  w_.world = std::make_unique<btDiscreteDynamicsWorld>(w_.dispatcher.get(), w_.broadphase.get(), w_.solver.get(),
                                                       w_.config.get());
  w_.world->setGravity(btVector3(0, 0, btScalar(-kGravity_m_s2)));
  btContactSolverInfo& info = w_.world->getSolverInfo();
  info.m_numIterations = options_.solver_iterations;
  info.m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS | SOLVER_ENABLE_FRICTION_DIRECTION_CACHING;
}

void TrialScene::AddTable() {
  // A thick box with its top face at z = 0, not a btStaticPlaneShape: a plane's infinite bounds
  // would pair it with every child of a compound object in every step.
  btCollisionShape* shape = w_.Own(std::make_unique<btBoxShape>(kTableHalfExtents_m));
  const btTransform T_world_table(btMatrix3x3::getIdentity(), btVector3(0, 0, -kTableHalfExtents_m.z()));
  table_ = w_.AddBody(shape, 0, btVector3(0, 0, 0), T_world_table, options_.table_friction);
}

void TrialScene::AddObject(const Eigen::Isometry3d& T_world_obj) {
  // Body frame at the centre of mass along the principal axes of inertia.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(object_.mass.inertia);
  Eigen::Matrix3d R_obj_body = eig.eigenvectors();
  if (R_obj_body.determinant() < 0) R_obj_body.col(2) = -R_obj_body.col(2);
  Eigen::Isometry3d T_obj_body = Eigen::Isometry3d::Identity();
  T_obj_body.linear() = R_obj_body;
  T_obj_body.translation() = object_.mass.center_of_mass;
  btCollisionShape* shape = ObjectShape(&w_, object_, T_obj_body.inverse(), options_.margin_m);
  const Eigen::Vector3d I_body = eig.eigenvalues().cwiseMax(kMinPrincipalMoment_kg_m2);
  body_ = w_.AddBody(shape, object_.mass.mass_kg, ToBt(I_body), ToBt(T_world_obj * T_obj_body),
                     options_.object_friction);
}

void TrialScene::AddGripper(const Eigen::Isometry3d& T_world_tool) {
  // A kinematic palm (the arm's flange is position controlled) and two finger bodies (finger link +
  // pad, in the pad's frame) on prismatic joints, all from the gripper's boxes at full opening.
  const auto boxes = GripperBoxes(gripper_, gripper_.stroke_max_m);
  auto box_shape = [&](const GripperBox& b) {
    auto s = std::make_unique<btBoxShape>(ToBt(b.half_extents_m));
    s->setMargin(btScalar(std::min(gripper_.collision_margin_m, 0.5 * b.half_extents_m.minCoeff())));
    return w_.Own(std::move(s));
  };
  Eigen::Isometry3d T_tool_pad[2];
  for (const auto& b : boxes)
    if (b.part == GripperBox::Part::kPad) T_tool_pad[b.side > 0] = b.T_grasp_box;
  auto palm_shape = std::make_unique<btCompoundShape>(true, 1);
  std::array<std::unique_ptr<btCompoundShape>, 2> finger_shape{std::make_unique<btCompoundShape>(true, 2),
                                                               std::make_unique<btCompoundShape>(true, 2)};
  for (const auto& b : boxes) {
    if (b.part == GripperBox::Part::kPalm) {
      palm_shape->addChildShape(ToBt(b.T_grasp_box), box_shape(b));
    } else {
      const int k = b.side > 0;
      finger_shape[k]->addChildShape(ToBt(T_tool_pad[k].inverse() * b.T_grasp_box), box_shape(b));
    }
  }
  palm_ = w_.AddBody(w_.Own(std::move(palm_shape)), 0, btVector3(0, 0, 0), ToBt(T_world_tool), gripper_.friction,
                     btCollisionObject::CF_KINEMATIC_OBJECT);
  for (int k = 0; k < 2; ++k) {
    btVector3 inertia;
    finger_shape[k]->calculateLocalInertia(btScalar(kFingerMass_kg), inertia);
    finger_[k] = w_.AddBody(w_.Own(std::move(finger_shape[k])), kFingerMass_kg, inertia,
                            ToBt(T_world_tool * T_tool_pad[k]), gripper_.friction, 0);
    finger_[k]->setFlags(finger_[k]->getFlags() | BT_DISABLE_WORLD_GRAVITY);
    finger_[k]->setGravity(btVector3(0, 0, 0));
    // The slider's axis (its frame's x) points in the pad's closing direction: +y for side -1, -y
    // for side +1.
    const Eigen::Isometry3d T_pad_slider = RotationZ(k == 0 ? M_PI / 2 : -M_PI / 2);
    auto s = std::make_unique<btSliderConstraint>(*palm_, *finger_[k], ToBt(T_tool_pad[k] * T_pad_slider),
                                                  ToBt(T_pad_slider), true);
    s->setLowerLinLimit(0);
    s->setUpperLinLimit(btScalar(travel_max_m_));
    s->setLowerAngLimit(0);
    s->setUpperAngLimit(0);
    s->setPoweredLinMotor(true);
    s->setMaxLinMotorForce(btScalar(force_n_));
    s->setTargetLinMotorVelocity(btScalar(kOpenFingerSpeed_m_s));
    slider_[k] = s.get();
    w_.world->addConstraint(s.get(), true);
    w_.constraints.push_back(std::move(s));
  }
}

// ---------------------------------------------------------------------------------------------

void TrialScene::SetPalm(const Eigen::Isometry3d& T_world_tool) {
  palm_->getMotionState()->setWorldTransform(ToBt(T_world_tool));
}

double TrialScene::Travel(int k) {
  slider_[k]->calculateTransforms(palm_->getCenterOfMassTransform(), finger_[k]->getCenterOfMassTransform());
  return slider_[k]->getLinearPos();
}

double TrialScene::Opening() { return gripper_.stroke_max_m - Travel(0) - Travel(1); }

void TrialScene::DriveFingers(double speed) {
  const double q0 = Travel(0), q1 = Travel(1);
  const double v_max = 2 * std::abs(speed);
  const double v0 = std::clamp(speed - kFingerCoupling_1_s * (q0 - q1), -v_max, v_max);
  const double v1 = std::clamp(speed - kFingerCoupling_1_s * (q1 - q0), -v_max, v_max);
  slider_[0]->setTargetLinMotorVelocity(btScalar(v0));
  slider_[1]->setTargetLinMotorVelocity(btScalar(v1));
}

/// Soft-finger torsional friction, which Bullet's point contacts lack (measured: a box held off its
/// centre pivots between the pads at a third of the torque a pad patch holds; Bullet's own spinning
/// friction locks at any setting; a torque applied between steps only slows the pivot). Each pad
/// gets a joint to the object that leaves every motion free but the twist about the closing axis,
/// which a motor with zero target velocity resists up to mu * grip force * pad_torsion_m: Coulomb
/// friction inside the solver.
void TrialScene::AddPadTorsion() {
  if (options_.pad_torsion_m <= 0) return;
  const double torque = gripper_.friction * options_.object_friction * force_n_ * options_.pad_torsion_m;
  for (int k = 0; k < 2; ++k) {
    const Eigen::Isometry3d T_finger_joint = RotationZ(M_PI / 2);  // the joint's x: the closing axis (tool y)
    const btTransform bt_finger_joint = ToBt(T_finger_joint);
    const btTransform bt_body_joint =
        body_->getWorldTransform().inverse() * finger_[k]->getWorldTransform() * bt_finger_joint;
    auto c = std::make_unique<btGeneric6DofSpring2Constraint>(*finger_[k], *body_, bt_finger_joint, bt_body_joint);
    c->setLinearLowerLimit(btVector3(1, 1, 1));  // lower > upper: free
    c->setLinearUpperLimit(btVector3(-1, -1, -1));
    c->setAngularLowerLimit(btVector3(1, 1, 1));
    c->setAngularUpperLimit(btVector3(-1, -1, -1));
    c->enableMotor(3, true);
    c->setTargetVelocity(3, 0);
    c->setMaxMotorForce(3, btScalar(torque));
    w_.world->addConstraint(c.get(), false);  // the pads must keep colliding with the object
    w_.constraints.push_back(std::move(c));
  }
}

void TrialScene::Step() { w_.world->stepSimulation(btScalar(options_.time_step_s), 0); }

Eigen::Isometry3d TrialScene::T_world_tool() const { return ToEigen(palm_->getWorldTransform()); }

Eigen::Vector3d TrialScene::ObjectCentre() const { return ToEigen(body_->getCenterOfMassPosition()); }

bool TrialScene::ObjectAtRest(double max_speed, double max_spin) const {
  return body_->getLinearVelocity().length() < max_speed && body_->getAngularVelocity().length() < max_spin;
}

bool TrialScene::PadTouches(int k, double distance) {
  return MinContactDistance(w_.dispatcher.get(), finger_[k], body_) < distance;
}

bool TrialScene::Held() { return PadTouches(0, kHeldContact_m) && PadTouches(1, kHeldContact_m); }

double TrialScene::GripperPenetration() {
  double d = std::numeric_limits<double>::infinity();
  for (const btRigidBody* g : {palm_, finger_[0], finger_[1]}) {
    d = std::min(d, MinContactDistance(w_.dispatcher.get(), g, body_));
    d = std::min(d, MinContactDistance(w_.dispatcher.get(), g, table_));
  }
  return -d;
}

}  // namespace gf::sim_internal
