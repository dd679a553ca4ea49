// Motion planning (coupled-inverted-pendulum.txt, Section 5.2, Fig. 5): a character's captured
// motion attached to its planned pendulum.
//
// Root: the upper body rides rigidly on the pendulum. Each character's pendulum frame has its
// origin at the pendulum's ground-projected COM and its heading along v_f (Eq. 1); the captured
// root is moved by the planned frame composed with the inverse of the reference frame at the same
// capture time, so the captured displacement between the pendulum frame and the root is kept.
//
// Feet: the footstep pattern generator. The support and swing phases of each foot come from the
// capture (anim/contacts.h on the captured foot heights and speeds). The local foot coordinates
// are sampled from the planned trajectory (the COM frame by default, the paper's cart frame as
// an option: FootFrame): the foot's map is the planned frame composed with the inverse of the
// reference frame at the same time. A support foot stays where it landed for the whole phase
// (the paper: "the end-effector stays at its desired position during each support phase"). A
// swing foot follows its captured path, carried from the last support's pin to where the current
// map puts it (smoothstep over the swing, at least min_swing_blend long), and lands where that
// brings it: on the map at touch-down after a full swing. The legs reach the feet by IK
// (anim/ik.h: hip and knee), and each foot keeps its captured orientation turned by its map, so
// a flat captured foot stays flat. Foot heights are the captured ones.
//
// Everything is causal in the planned trajectory (only the capture is looked ahead in, for the
// phase boundaries), so a live loop can map frame by frame.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/anim/contacts.h"
#include "tandem/anim/ik.h"
#include "tandem/anim/motion.h"
#include "tandem/cipc/cipc.h"
#include "tandem/core/error.h"

namespace tandem::cipc {

// A rigid frame on the ground: origin and heading (rotation about Z, radians from +X).
struct GroundFrame {
  Vec2 origin = Vec2::Zero();  // [m]
  double heading = 0;          // [rad]
};

// A rigid motion of the ground plane (turn about Z by `angle`, then translate).
struct GroundMap {
  double angle = 0;                 // [rad]
  Vec2 translation = Vec2::Zero();  // [m]

  Vec2 Apply(const Vec2& p) const;
  // to ∘ from⁻¹: the map taking `from`'s local coordinates to `to`'s.
  static GroundMap Between(const GroundFrame& from, const GroundFrame& to);
};

// One character's pendulum frames at one time: the COM frame (root) and the cart frame (feet).
struct PendulumFrames {
  GroundFrame com;
  GroundFrame cart;
};

// Both characters' frames from a CIPC state: origins at the COM and the cart, heading along v_f.
std::array<PendulumFrames, 2> MakePendulumFrames(const CipcModel& model, const CipcState& state);

// Which pendulum frame the footstep pattern samples for the local foot coordinates.
//   kCom: the COM frame, as the root (the default). Our departure from the paper: the edited
//     linear pendulums lean up to 0.3 rad more than the reference, which moves their carts
//     10-25 cm away from where the body (riding on the COM) can reach; take 10 with D = 0.2 m,
//     W = 0.3 rad/s left feet up to 27 cm from their targets (4 cm with kCom).
//   kCart: the cart frame (the paper's Fig. 5).
enum class FootFrame : std::uint8_t { kCom, kCart };

struct MappingOptions {
  double total_mass = 70.0;  // [kg] > 0, for the body model (feet, floor)
  FootFrame foot_frame = FootFrame::kCom;
  anim::ContactThresholds contacts;  // support phases from the capture
  anim::IkOptions ik{.chain_length = 2, .max_iterations = 20, .tolerance = 5e-4};  // hip + knee
  // [s] >= 0: shortest blend of a swing from the last pin to the current map; a shorter swing
  // lands before the blend is done and its pin keeps the rest, which the next swing removes
  double min_swing_blend = 0.25;
};

// A captured take prepared for mapping.
struct CapturedCharacter {
  std::string name;
  anim::Motion motion;
  anim::BodyModel body;
  double floor = 0;                 // [m] floor height of the take
  std::array<int, 2> foot_joint{};  // left, right: the joints the legs' IK moves
  std::array<int, 2> foot_body{};   // body index of each foot (ground clearance)
  std::vector<Transform> joints_w;  // (num_frames x njoints) captured FK
  // per foot, per frame: in support (captured contact)
  std::array<std::vector<std::uint8_t>, 2> contact;
  // per foot, per frame: touch-down frame of the support phase the frame is in or, in a swing,
  // of the next support phase (-1: none follows)
  std::array<std::vector<int>, 2> touch_down;
  // per foot, per frame in a swing: the last support frame before it (-1: none)
  std::array<std::vector<int>, 2> lift_off;

  int num_frames() const { return motion.num_frames; }
  const Transform& joint_w(int frame, int joint) const {
    return joints_w[static_cast<std::size_t>(frame) * motion.num_joints() + joint];
  }
};

// Prepares a take: body model, floor, feet and their captured support phases. Fails, naming the
// take, if its skeleton lacks the joints of the body model (two legs with feet among them) or
// the options are out of range.
Result<CapturedCharacter> PrepareCharacter(anim::Motion motion, std::string_view name,
                                           const MappingOptions& options = {});

enum class MappingMode : std::uint8_t {
  kFootsteps,  // root from the pendulum, footstep pattern, leg IK (Section 5.2)
  kStitch,     // root from the pendulum only, captured limbs as they are (the Fig. 10a baseline)
};

// One mapped frame.
struct MappedFrame {
  anim::Pose pose;                     // of the original skeleton
  std::array<Vec3, 2> foot_w{};        // [m] the foot joints, world
  std::array<bool, 2> contact{};       // captured support phase of each foot
  double lowest_foot_above_floor = 0;  // [m] of the two feet's geometry (negative: below)
  double ik_error = 0;                 // [m] largest foot target error left by the IK
};

// Maps one character frame by frame (call Map with frames 0, 1, 2, ... in order).
class MotionMapper {
 public:
  MotionMapper(const CapturedCharacter& character, MappingMode mode,
               const MappingOptions& options = {});

  // The pose at capture frame `frame` (clamped to the take) for the reference and planned
  // pendulum frames of this character at that time.
  MappedFrame Map(int frame, const PendulumFrames& reference, const PendulumFrames& planned);

 private:
  const CapturedCharacter& character_;
  MappingMode mode_;
  MappingOptions options_;
  // per foot, of the support phase in progress or last finished: its map's turn and where the
  // foot is pinned
  std::array<double, 2> support_angle_{};
  std::array<Vec2, 2> pinned_{Vec2::Zero(), Vec2::Zero()};
  std::array<int, 2> support_start_{-1, -1};
  std::vector<Transform> world_;
};

}  // namespace tandem::cipc
