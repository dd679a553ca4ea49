// Scene files (TOML): what `tandem run` and `tandem serve` simulate. The format is documented in
// docs/scene-format.md; every bad field is an Error naming file:line:column, the field's path
// (e.g. "character[0].kd.alpha") and why.
//
// These are plain data as the file states them (paths resolved against the scene file's folder);
// apps turn them into a physics world and controllers.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tandem/core/error.h"
#include "tandem/core/math.h"
#include "tandem/io/example_constraints.h"

namespace tandem::io {

// How a character is driven.
enum class SceneController {
  kKd,         // the KD controller (Cartesian servo scaled by y + joint tracker)
  kKinematic,  // pure playback: the pose is set every step; other bodies are pushed, it is not
  kRagdoll,    // no control at all: passive joints (damping only)
};

// The KD controller's parameters (docs/kd-control.md has the meaning, units and ranges).
struct SceneKd {
  // y: either fixed for every body, or the support rule y = alpha^k (Eq. 8)
  std::optional<double> y;                    // [0, 1]; set: fixed y, alpha ignored
  double alpha = 0.5;                         // [0, 1] support rule discount per body
  std::map<std::string, double> y_overrides;  // segment name ("thorax", "hand_l") -> fixed y
  std::string airborne = "from_root";         // "from_root" | "pure_dynamic" | "hold"
  // [s] >= 0 how long "from_root" holds up a character that touches nothing; unset: the
  // motion's own longest flight (docs/kd-control.md)
  std::optional<double> max_unsupported;
  bool through_supports = true;  // the servos through the supports (KdParams::through_supports)
  // Cartesian servo (Eq. 5)
  std::optional<double> kp;                // [N/m]   stiffness; unset: controller default
  std::optional<double> dp;                // [N s/m] damping
  std::optional<double> max_force;         // [N]     saturation of the bounded form
  std::optional<double> saturation_s;      // [1/m]   s of Eq. 6
  std::string saturation = "bounded";      // "bounded" | "paper"
  std::string damping = "velocity_error";  // "velocity_error" | "absolute"
  // joint tracker (Eq. 7)
  std::optional<double> kq;     // [N m/rad]
  std::optional<double> dq;     // [N m s/rad]
  std::string tracker = "pd";   // "pd" | "stable_pd"
  double strength_scale = 1.0;  // multiplies every joint's torque limit, > 0
  // hit response (control/hit_response.h): a struck body goes limp and recovers
  bool hit_response = true;
  std::optional<double> hit_relaxed_gain;   // [0, 1] gain scale right after a full hit
  std::optional<double> hit_recovery_time;  // [s] > 0, back to full gains
};

// An LS policy (docs/ls-control.md): the character's motion (a capture or a live performer) is
// the literal pose q_rt, the example clip the symbolic pose q_exp; the LS rule picks x per joint
// from the effectors' constraint states, and pose repair meets the example's constraints.
struct SceneLs {
  // the example: an [[action]] of an ACTIONS.toml (its clip, start, end and constraints), or a
  // clip given directly
  std::optional<std::filesystem::path> actions;  // ACTIONS.toml, resolved
  std::string action;                            // its name; empty: the first action
  std::optional<std::filesystem::path> example;  // BVH, resolved (instead of actions)
  std::optional<double> start;                   // [s] example part, clip time (example only)
  std::optional<double> end;                     // [s]
  std::vector<ExampleConstraint> constraints;    // added to the action's own
  bool loop = true;        // the example part repeats; else it holds its last pose
  double halflife = 0.15;  // [s] >= 0, smoothing of x (SmoothLsWeights)
  std::vector<anim::Segment> effectors = {anim::Segment::kHead, anim::Segment::kHandLeft,
                                          anim::Segment::kHandRight, anim::Segment::kFootLeft,
                                          anim::Segment::kFootRight};
  // effectors taken as constrained for the performer; unset: detected (floor contact)
  std::optional<std::vector<anim::Segment>> performer_constrained;
  std::string root = "example";  // "example" | "performer": whose root translation q^ keeps
  int repair_iterations = 60;    // >= 1, IK iterations per frame
  // q_exp's time from a recognizer following the performance (paper 1, section 3), instead of
  // the example's own clock: a model written by `tandem recognize train`, resolved. The action
  // it follows is `action` (with `actions`: the [[action]] chosen, whose name the model must
  // have; with `example`: required, a name in the model). The file is read by apps, so the
  // places of the keys are kept for their errors.
  std::optional<std::filesystem::path> recognizer;
  // with a recognizer: while it does not follow the performer (before the action, after it),
  // q_exp's clock "play"s the example on its own clock, or "hold"s where it is
  std::string unrecognized = "play";
  double jump_halflife = 0.1;    // [s] >= 0, LsPolicySpec::jump_halflife
  double touch_halflife = 0.02;  // [s] >= 0, LsPolicySpec::touch_halflife
  std::string recognizer_where;  // "file:line:column" of the recognizer key
  std::string action_where;      // "file:line:column" of the action key; empty if absent
};

// A body holding on to a world point over a time window ([[character.grip]]): a hand on a bar.
struct SceneGrip {
  anim::Segment segment = anim::Segment::kHandLeft;
  Vec3 target = Vec3::Zero();  // [m] world point the segment's joint (a wrist) holds on to
  double start = 0;            // [s] scene time it takes hold
  std::optional<double> end;   // [s] lets go; unset: holds to the end
};

// One controller of a supervised character's pool ([[character.controllers]]; the second
// paper's controllers, controllers/registry.h).
struct SceneControllerDef {
  std::string name;  // unique in the pool; letters, digits, '_' and '-'
  std::string type = "clip";
  std::vector<std::filesystem::path> clips;  // BVH, resolved; empty: the character's motion
  bool loop = false;                         // the clips play over and over (root motion)
  double threshold = 0.2;                    // [rad] >= 0, Eq. 1: bids under this
  double contact_threshold = 0;              // [rad] >= 0, a touch under this is absorbed
  double velocity_weight = 0.1;              // [s] >= 0, Eq. 1's velocity weights per position's
  std::map<std::string, double> weights;     // segment -> its position weight (>= 0), over defaults
  std::vector<std::string> passive;          // objects and characters passive while it plays
  double settle_time = 1.0;                  // [s] > 0, its tracking controller's
  double settle_error = 0.05;                // [m] > 0
  bool reach = true;                         // protective: false for a limp fall
  double horizon = 0.6;                      // [s] reflex: how far ahead it looks
  double margin = 0.3;                       // [m] reflex: closest approach to the head
  std::string where;                         // "file:line:column" of the definition
};

// A character's supervisor ([character.supervisor]).
struct SceneSupervisor {
  double rate = 60;                  // [Hz] > 0, arbitration
  std::string blend = "spline";      // "spline" | "linear", D->K and K->K
  double blend_time = 0.5;           // [s] > 0, D->K
  double kk_blend_time = 0.5;        // [s] > 0, K->K
  std::string start;                 // a controller of the pool; empty: the first
  std::vector<std::string> passive;  // objects and characters always passive to the character
  std::string where;
};

struct SceneCharacter {
  std::string name;              // unique; the first is the scene's main character
  std::filesystem::path motion;  // BVH, resolved against the scene file's folder
  double start = 0;              // [s] time in the motion at scene time 0, >= 0
  bool loop = false;             // loop the motion past its end (else hold the last pose)
  Vec3 offset = Vec3::Zero();    // [m] world translation added to the motion
  double yaw = 0;                // [rad] world turn about Z applied to the motion
  double mass = 70;              // [kg] total mass, > 0
  std::optional<std::filesystem::path> mapping;  // TOML body mapping
  std::optional<double> scale;                   // [m per BVH unit], unset: detect
  SceneController controller = SceneController::kKd;
  SceneKd kd;
  std::optional<SceneLs> ls;     // [character.ls]
  std::vector<SceneGrip> grips;  // [[character.grip]], kd and ragdoll characters only
  // a supervisor over a pool of controllers (kd characters only); its pool is `controllers`, or
  // without any, one clip controller "motion" playing the character's motion
  std::optional<SceneSupervisor> supervisor;
  std::vector<SceneControllerDef> controllers;
};

// A launch at `time`: either absolute (`position`, `velocity`) or aimed at a character's body
// (`target` "name:segment", starting at `from` relative to that body's position, at `speed`,
// aimed to hit it with gravity accounted for).
struct SceneLaunch {
  double time = 0;                    // [s] scene time
  std::optional<Vec3> position;       // [m]   absolute launches
  std::optional<Vec3> velocity;       // [m/s]
  std::optional<std::string> target;  // aimed launches: "actor:thorax"
  Vec3 from = Vec3(2, 0, 0);          // [m] start relative to the target body
  double speed = 6;                   // [m/s] > 0
};

struct SceneObject {
  std::string name;                         // unique among objects; letters, digits, '_' and '-'
  std::string shape = "sphere";             // "sphere" | "box" | "capsule"
  double radius = 0.1;                      // [m] sphere, capsule
  double half_length = 0.2;                 // [m] capsule (along its local z)
  Vec3 half_extents = Vec3(0.1, 0.1, 0.1);  // [m] box
  double mass = 1;                          // [kg] dynamic objects, > 0
  bool dynamic = true;
  Vec3 position = Vec3::Zero();  // [m] initial
  Vec3 rotation = Vec3::Zero();  // [rad] initial orientation as a rotation vector
  Vec3 velocity = Vec3::Zero();  // [m/s] initial
  double friction = 0.8;         // >= 0
  std::vector<SceneLaunch> launches;
};

struct Scene {
  std::filesystem::path file;              // the scene file itself
  double duration = 5;                     // [s] > 0
  double timestep = 0.001;                 // [s] (0, 0.05]
  Vec3 gravity = Vec3(0, 0, -9.81);        // [m/s^2]
  double ground_friction = 1.0;            // > 0
  double output_rate = 60;                 // [Hz] frames written to BVH/glTF/metrics, > 0
  std::vector<SceneCharacter> characters;  // at least one
  std::vector<SceneObject> objects;
};

Result<Scene> ParseScene(std::string_view text, const std::filesystem::path& file);
Result<Scene> ReadScene(const std::filesystem::path& file);

}  // namespace tandem::io
