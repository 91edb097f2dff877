// Reach inverse kinematics (dissertation, Design §7): turning a chain of joints so
// a point on the effector (the palm) reaches a world target, within joint limits.
//
// Three solvers share one interface (ReachSolver):
// * adaptive — the dissertation's method. For each joint of the chain, for each
//   degree of freedom, try the angle ± v and keep the better one if it brings the
//   effector closer; when the accepted direction reverses v halves (the joint was
//   "shaking"), otherwise it grows ×1.5 up to the maximum speed; with no
//   improvement either way v halves. One sweep over the chain is one iteration.
//   Its per-DOF steps live in the ReachGoal, so reach_system continues the search
//   tick after tick and follows a moving target.
// * ccd — cyclic coordinate descent: each joint in turn (tip first) is rotated to
//   point the effector at the target, at most 1 rad per step (undamped, a limb
//   swings the short way round into its limits and sticks: 97% of random targets
//   against 99%), the rotation decomposed into the joint's x/y/z angles
//   (systems::rotation_angles, nearest the current ones) and clamped.
// * fabrik — FABRIK on the positions of the chain's joint centres and the effector
//   point, converted back to angles joint by joint from the base: the smallest
//   rotation taking the current bone onto the solved one, then a twist about it
//   that turns the next bone towards its solved direction (positions fix no twist,
//   yet the elbow's hinge plane hangs on the shoulder's), decomposed on whichever
//   Euler branch survives the limits best, and clamped. Each iteration starts from
//   the clamped pose's actual positions, so limits are never left; when an
//   iteration does not improve (the projection stalled the position solve, say an
//   elbow that would have to bend backwards) a CCD sweep moves the pose on, and
//   the best pose seen is kept. Without the twist 11% of random targets are
//   reached, with it 78%, with the branch choice 94%, with the CCD sweeps 99%.
// Chains that bend the legs (pin_feet) must also keep the person standing: both
// ankles where they were (one root translation, the mean of the two corrections;
// a difference between the feet is penalised), the soles flat (the foot joints
// counter-rotate within their limits, a tilt left over is penalised), and the
// centre of mass (Dempster's segment masses) above the soles. Balance is kept by
// projection, the ankle strategy: when the centre of mass leaves the support area
// the root joint (the Hip, first in the chain) leans the whole body about the
// ankles until it is back. The searches minimise distance + 10 × the penalties.
// The adaptive search tilts the pelvis over the legs (the Hip's x turn carries the
// thighs back the other way), the hip bend a person stoops with, since leaning the
// whole body is the balance's job. Legs are no rotation about a fixed centre once
// the feet hold still, so CCD and FABRIK move the links that move the feet with
// one adaptive sweep per iteration and turn only the others themselves, halving
// a turn that would tip the body off balance.
//
// Every solver keeps each angle within the body's limits (for a mirrored link,
// within both joints' limits), writes the chain's angles into pose.angles and
// recomputes pose.world with systems::compute_pose (only the chain's subtrees when
// the root does not move). An unreachable target gives reached = false and the
// best distance found.
//
//   auto chain = std::make_shared<const ReachChain>(systems::arm_chain(model, Side::right, false));
//   auto solver = systems::make_reach_solver(ReachSolverKind::adaptive);
//   ReachResult r = solver->solve(*layout, pose, root, *chain, target, 200, 0.02f);
#pragma once
#include <memory>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "components/body_model.hpp"
#include "components/joint.hpp"
#include "components/person.hpp"
#include "components/reach.hpp"
#include "components/transform.hpp"
#include "ecs/system.hpp"
#include "ecs/world.hpp"

namespace simhuman::systems {

/// The dissertation's arm chain for one side: Abdomen (to bend the body), Chest
/// (the spine is two joints in this body: with both the adaptive search reaches
/// 100% of random reachable targets against 99.0% with the abdomen alone, in 14.6
/// sweeps against 17.5), <Side>_Shoulder, <Side>_Forearm; the effector is
/// <Side>_Hand at the centre of the hand mesh's vertices (the palm).
/// with_legs puts the Hip first (the pelvis tilts: a stoop), adds Left_Thigh
/// (mirror Right_Thigh) and Left_Shin (mirror Right_Shin), pins the feet
/// (Left_Foot, Right_Foot) and fills the balance model (segment masses, support
/// area from the foot meshes), so the body bends at the hips and knees to reach
/// low (a ball on the floor) while standing. Throws std::invalid_argument naming
/// the missing joint (or the hand mesh) for a body without them.
ReachChain arm_chain(const BodyModel& body, Side side, bool with_legs);

/// The effector point of `chain` in world space under `pose.world`.
glm::vec3 effector_position(const SkeletonLayout& layout, const SkeletonPose& pose, const ReachChain& chain);

/// Checks that a chain fits a layout: indices in range, mirrored links with
/// overlapping limits. Throws std::invalid_argument saying what is wrong.
void validate_chain(const SkeletonLayout& layout, const ReachChain& chain);

/// An IK method. solve() starts from pose.angles (pose.world must be current for
/// the joints outside the chain's subtrees, as compute_pose needs), runs at most
/// max_iterations sweeps or until the effector point is within `tolerance`
/// (metres) of `target` (world), and leaves the result in pose. `root` is the
/// person's model-to-world matrix (systems::root_matrix). For pin_feet chains the
/// feet are held at their world positions in the incoming pose (their joints'
/// angles are written too, kept flat), and the root translation that does it is
/// in the result (pose.world includes it). A solver
/// object keeps no state between calls (the adaptive steps start at 0.1 rad).
/// Throws std::invalid_argument for a chain that does not fit the layout or a
/// non-finite target.
class ReachSolver {
 public:
  virtual ~ReachSolver() = default;
  virtual ReachResult solve(const SkeletonLayout& layout, SkeletonPose& pose, const glm::mat4& root,
                            const ReachChain& chain, glm::vec3 target, int max_iterations, float tolerance) = 0;
};

std::unique_ptr<ReachSolver> make_reach_solver(ReachSolverKind kind);
/// "adaptive", "ccd" or "fabrik".
const char* reach_solver_name(ReachSolverKind kind);

/// One fixed step of every active ReachGoal: gathers the person's joint angles,
/// runs goal.iterations_per_tick sweeps of goal.solver (the adaptive state lives in
/// the goal), writes the chain joints' angles back with Joint::set_angles (for
/// pin_feet chains the foot joints' too, kept flat) and stores goal.result. Joints held fixed by the joint level of detail are not
/// turned. For pin_feet chains the feet anchors are taken on the first tick (from
/// the feet's JointTransforms when they have them, else from the angles) and the
/// root correction is left in goal.root_offset — RootTransform is only read here,
/// so the walker can own it; add the offset with reach_root_system (or by hand).
/// Schedule it in FixedUpdate after the walker and before the skeleton system.
void reach_system(ecs::Query<const Person, const RootTransform, ReachGoal> goals, ecs::Query<Joint> joints,
                  ecs::Query<const JointTransform> transforms);

/// Applies each ReachGoal's pending root_offset to the person's RootTransform and
/// zeroes it. Schedule it right after reach_system (and before the skeleton system)
/// when nothing else moves the root during a reach.
void reach_root_system(ecs::Query<ReachGoal, RootTransform> goals);

/// Gives the person a ReachGoal for `target` (world, metres) with `chain`.
/// Restarting with the same chain and solver keeps the adaptive steps and the feet
/// anchors (so calling it every tick with a moving target is fine); otherwise the
/// search state starts afresh. Throws ecs::Error if the entity is not a person and
/// std::invalid_argument for a null chain, one that does not fit the body, or a
/// non-finite target.
void start_reach(ecs::World& w, ecs::Entity person, glm::vec3 target, std::shared_ptr<const ReachChain> chain,
                 ReachSolverKind solver = ReachSolverKind::adaptive);
/// Removes the person's ReachGoal (the joints keep their angles). Throws ecs::Error
/// if the entity is not a person.
void stop_reach(ecs::World& w, ecs::Entity person);
/// The ReachGoal start_reach gives a person of that skeleton layout (for a system
/// that adds it through its commands). Throws std::invalid_argument as start_reach.
ReachGoal make_reach_goal(std::shared_ptr<const SkeletonLayout> layout, glm::vec3 target,
                          std::shared_ptr<const ReachChain> chain, ReachSolverKind solver = ReachSolverKind::adaptive);

}  // namespace simhuman::systems
