// Goal-directed behaviour (dissertation, Design §7): the look-decide-act agent that
// makes a human follow, catch, grasp, kick and throw a ball, and the shared action
// assets (reach chains, throw and kick clips) it drives the body with.
//
// The agent only decides; it acts through the other systems' inputs: the Walker's
// command and turn request (systems/walk.hpp), a ReachGoal (systems/reach.hpp), a
// KeyframePlayer (systems/keyframe.hpp), and Grasped / IgnorePerson on the ball
// (systems/physics.hpp).
#pragma once
#include <array>
#include <cstdint>
#include <memory>

#include <glm/vec3.hpp>

#include "components/keyframe.hpp"
#include "components/reach.hpp"
#include "ecs/entity.hpp"

namespace simhuman {

/// One body's actions, shared by every human of that body (built by systems::make_action_set).
struct ActionSet {
  std::array<std::shared_ptr<const ReachChain>, 2> reach;      ///< by Side: Abdomen, Shoulder, Forearm
  std::array<std::shared_ptr<const ReachChain>, 2> reach_low;  ///< by Side: the same with hips and knees (bending down)
  std::array<std::shared_ptr<const KeyframeClip>, 2> throw_clip;  ///< by throwing hand (Side); arms and trunk only
  std::shared_ptr<const KeyframeClip> kick_clip;               ///< right-foot kick
  std::shared_ptr<const KeyframeClip> rest_clip;               ///< arms and trunk back to the rest pose (legs: the walker's)
  std::shared_ptr<const PoseKey> rest_pose;                    ///< the whole rest pose (standing up after bending)
  float release_time = 0.55f;  ///< seconds into a throw clip at which the ball leaves the hand
  float kick_contact_time = 0.45f;  ///< seconds into the kick clip at which the foot is fastest
  std::array<std::uint16_t, 2> hand{};      ///< hand joint index by Side
  std::array<std::uint16_t, 2> shoulder{};  ///< shoulder joint index by Side
  std::array<glm::vec3, 2> palm{};          ///< palm centre in the hand's rest-pose model space, m
  float arm_reach = 0.6f;    ///< shoulder to palm, arm straight, m
  float shoulder_height = 1.4f;  ///< rest pose, m
  float stature = 1.75f;     ///< m
};

/// What an agent is doing (the "decide" outcome).
enum class AgentTask : std::uint8_t {
  idle,       ///< standing at home facing the partner, watching the ball
  chase,      ///< the ball is free: walk to it, reach (bending for a low one) and grasp it
  receive,    ///< the ball was thrown to me: reach for where it will pass and catch it
  aim,        ///< holding the ball: stop, wait for the partner, turn to face them
  throwing,   ///< playing the throw clip; the ball leaves the hand at the release time
  kicking,    ///< playing the kick clip
  return_home,  ///< walk back to the home spot, then turn to face the partner
};
const char* agent_task_name(AgentTask t);

/// The agent on a person (the per-human state of look-decide-act).
struct Agent {
  // Configuration.
  ecs::Entity ball;             ///< the ball it plays with
  ecs::Entity partner;          ///< whom it throws to (null: it keeps the ball)
  glm::vec3 home{0.0f};         ///< where it returns to, world, m (floor)
  float field_of_view = 3.49f;  ///< full horizontal angle it sees the ball in, radians (≈200°, a human's)
  float catch_radius = 0.16f;   ///< ball centre to palm centre that counts as in the hand, m
  float step_length = 0.7f;     ///< the walker's own step length (attach time), m; shortened for a last few steps
  bool throw_back = true;       ///< after catching, throw to the partner
  bool fetch = true;            ///< goes after a free ball when it is the nearest (false: only when asked)
  /// A ball resting on the floor is kicked to the partner instead of picked up: the
  /// agent walks behind it, faces the partner and kicks with the right foot.
  bool kick_passes = false;
  /// How well it throws: the standard deviation of where the ball comes down
  /// around the aim point, horizontally, m (0: perfectly; people: a few decimetres).
  float throw_spread = 0;
  std::uint32_t rng = 0x9e3779b9u;  ///< its own random stream (xorshift32), for the throws' spread
  std::shared_ptr<const ActionSet> actions;

  // State.
  AgentTask task = AgentTask::idle;
  float task_time = 0;          ///< seconds in the current task
  Side hand = Side::right;      ///< the hand that reaches / holds / throws
  glm::vec3 seen_ball{0.0f};    ///< where the ball was last seen, world, m
  bool ball_seen = false;       ///< the ball was in view at the last look
  bool holding = false;         ///< the ball is in my hand
  bool released = false;        ///< during a throw: the ball has left the hand
  bool turn_issued = false;     ///< a turn request is under way for the current goal
  float reach_time = 0;         ///< seconds the current reach for a free ball has lasted
  float approach = 0;           ///< how much closer than arm's length to walk to a free ball, m
  glm::vec3 aim_point{0.0f};    ///< during a throw: the point the ball is thrown to, world, m
};

/// On a person: turn the head (Neck and Head joints, within their limits) to look
/// at a world point. The agent keeps it on the ball; the facade's look_at sets it.
struct LookAt {
  glm::vec3 target{0.0f};  ///< world, m
  float neck_share = 0.4f; ///< fraction of the turn taken by the neck, the rest by the head
};

/// Who is playing with a ball (on the ball entity, kept by the agents).
struct BallPlay {
  ecs::Entity thrower;          ///< who threw it last (null before the first throw)
  ecs::Entity receiver;         ///< whom it is flying to; null when nobody is to catch it
  ecs::Entity chaser;           ///< who goes after it while it is free
  ecs::Entity holder;           ///< who holds it (null when free)
  bool in_flight = false;       ///< thrown and not yet caught or landed
  double release_time = 0;      ///< sim time of the last throw, s
  glm::vec3 aim{0.0f};          ///< the point the last throw was aimed at, world, m
};

/// Counters of the ball game (a resource, optional: added by add_agents).
struct PlayStats {
  std::uint64_t throws = 0;
  std::uint64_t catches = 0;     ///< thrown balls caught before they touched the floor
  std::uint64_t drops = 0;       ///< thrown balls that reached the floor (or a wall) first
  std::uint64_t pickups = 0;     ///< free balls grasped after a chase
  std::uint64_t kicks = 0;
  double first_throw_time = -1;  ///< sim time, s
  double last_throw_time = -1;   ///< sim time, s
  double max_aim_error = 0;      ///< largest distance of a catch from the thrower's aim point, m (the throw's error plus where the hand met it)
};

}  // namespace simhuman
