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
  std::string airborne = "from_root";         // "from_root" | "pure_dynamic"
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
