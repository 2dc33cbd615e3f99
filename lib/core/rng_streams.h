// The named random streams. Work draws from Rng(seed, {stream, item...}) (core/random.h); every stream
// id that is not a HashString of a name lives here, so that two kinds of work never share a stream by
// accident, and changing one (which changes every output drawn from it) is a visible edit of this file.
// The values are the ones each stage has always used: outputs for a seed are unchanged.
#pragma once

#include <cstdint>

namespace gf::stream {

// grasps (PlanGrasps): the first id of each of its four streams; the second is the item's index.
inline constexpr uint64_t kGraspAntipodalSample = 1;    ///< i-th antipodal surface sample
inline constexpr uint64_t kGraspApproachDirection = 2;  ///< i-th random approach direction
inline constexpr uint64_t kGraspAnnealRun = 3;          ///< j-th simulated-annealing run
inline constexpr uint64_t kGraspRobustness = 4;         ///< pose perturbations of the i-th grasp's robust epsilon
/// PlanGraspsNearTargets: {5, k, i} the i-th pose drawn in target k's region; {5, k} the seed of
/// target k's annealing and robustness streams (the four above under another seed).
inline constexpr uint64_t kGraspTargetSeeded = 5;

// sim: the second id of a trial's streams (the first is the trial's id).
inline constexpr uint64_t kSimPoseNoise = 0x5151;  ///< the trial's gripper pose noise
inline constexpr uint64_t kSimShake = 0x5ace;      ///< the phase of the trial's shake

// runtime
inline constexpr uint64_t kNaiveProposal = 0x4e41495645ULL;  ///< "NAIVE": the Naive proposal's offset
inline constexpr uint64_t kUnitSpherePoints = 0x5352ULL;     ///< "SR": SRNet's unit-sphere query points
inline constexpr uint64_t kMeshSurfaceSample = 0x4d455348ULL;  ///< "MESH": surface samples of a library mesh

// labels check: the seed of the dense samples of the surface under an exemplar's pads.
inline constexpr uint64_t kLabelsCheckPadSurface = 0x1abe15;

}  // namespace gf::stream
