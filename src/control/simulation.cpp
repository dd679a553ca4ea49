#include "tandem/control/simulation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "tandem/anim/kinematics.h"
#include "tandem/anim/loop.h"
#include "tandem/anim/sampling.h"
#include "tandem/core/assert.h"

namespace tandem::control {

std::string_view EventKindName(EventKind kind) {
  switch (kind) {
    case EventKind::kContactBegin:
      return "contact_begin";
    case EventKind::kFall:
      return "fall";
    case EventKind::kDivergence:
      return "divergence";
    case EventKind::kLaunch:
      return "launch";
    case EventKind::kMotionEnd:
      return "motion_end";
    case EventKind::kUnsupported:
      return "unsupported";
    case EventKind::kControllerSwitch:
      return "controller_switch";
    case EventKind::kControllerFailed:
      return "controller_failed";
    case EventKind::kControllerCycle:
      return "controller_cycle";
  }
  return "event";
}

namespace {

// [s] a body out of touch this long touches anew (contact_begin): the solver's contacts of a
// resting foot come and go every few milliseconds, a lifted foot stays up for 0.3 s or more
constexpr double kContactGap = 0.1;
// [s] the airborne rule's virtual support holds a character that touches nothing for as long as
// its motion's own longest flight, at most this (no human flight under gravity lasts a second:
// it would need a 1.2 m jump), plus kUnsupportedMargin for the solver's contacts of a walking
// foot, which come and go
constexpr double kLongestFlight = 1.0;
constexpr double kUnsupportedMargin = 0.15;

// [-] the least upward component of a contact's normal on a trunk part that it lies on
constexpr double kLyingNormal = 0.7;

// the bodies on which a character lies when it is down, and how far above the ground the
// target's may be for a touch to mean a fall [m]
constexpr anim::Segment kTrunkParts[] = {anim::Segment::kPelvis, anim::Segment::kAbdomen,
                                         anim::Segment::kThorax, anim::Segment::kHead};
constexpr int kNumTrunkParts = 4;
constexpr double kTrunkClearance = 0.25;

bool InvolvesCharacter(const physics::Contact& c, int character) {
  return (c.a.kind == physics::ContactSide::Kind::kCharacter && c.a.index == character) ||
         (c.b.kind == physics::ContactSide::Kind::kCharacter && c.b.index == character);
}

}  // namespace

anim::Motion PlaceMotion(const anim::Motion& motion, const anim::BodyModel& body, double yaw,
                         const Vec3& offset, CapturePreparation* report) {
  anim::Motion out = motion;
  const anim::Floor floor = anim::FitFloor(body, motion);
  anim::MoveMotion(out, floor.level);
  const anim::Planting planting = anim::PlantFeet(body, out);
  const Transform place{Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ())), offset};
  anim::MoveMotion(out, place);
  if (report) {
    report->floor = floor;
    report->planting = planting;
    report->placement = place * floor.level;
  }
  return out;
}

Result<CharacterSetup> PrepareCharacter(std::string name, const anim::Motion& capture,
                                        const anim::BodyModelOptions& options, double yaw,
                                        const Vec3& offset) {
  if (capture.num_frames < 1) return Error{"cannot prepare the character", name, "no frames"};
  // a pasted-on T-pose in front of the capture would teleport the character in its first step
  const int leading = anim::LeadingPoseFrames(capture);
  const anim::Motion motion =
      leading > 0 ? anim::ExtractRange(capture, leading / capture.frame_rate, capture.duration())
                  : capture;
  auto body = anim::BuildBodyModel(motion, options);
  if (!body) return body.error();
  CharacterSetup setup{.name = std::move(name), .body = std::move(*body)};
  setup.preparation.leading_frames = leading;
  setup.preparation.leading_time = leading / capture.frame_rate;
  setup.motion = PlaceMotion(motion, setup.body, yaw, offset, &setup.preparation);
  return setup;
}

Result<LsPolicy> CreateLsPolicy(const CharacterSetup& setup) {
  TANDEM_ASSERT(setup.ls.has_value(), "the character has an LS policy");
  LsPolicySpec spec = *setup.ls;
  for (const GripSetup& g : setup.grips) {
    if (g.body < 0 || g.body >= setup.body.num_bodies()) {
      return Error{"cannot set up the LS policy", setup.name, "a grip's body is not on the body"};
    }
    spec.holds.push_back(
        {.effector = setup.body.bodies[g.body].segment, .start = g.start, .end = g.end});
  }
  return LsPolicy::Create(std::move(spec));
}

Simulation::Simulation(SimulationSpec spec, physics::World world)
    : spec_(std::move(spec)), world_(std::move(world)) {}

Result<Simulation> Simulation::Create(SimulationSpec spec) {
  physics::WorldSpec ws;
  ws.timestep = spec.timestep;
  ws.gravity = spec.gravity;
  ws.ground_friction = spec.ground_friction;
  for (const CharacterSetup& c : spec.characters) {
    if (c.motion.num_frames < 1) {
      return Error{"cannot set up the simulation", c.name, "the character's motion is empty"};
    }
    ws.characters.push_back(
        physics::CharacterSpec{.name = c.name, .body = c.body, .joint_damping = c.joint_damping});
  }
  ws.objects = spec.objects;
  for (std::size_t c = 0; c < spec.characters.size(); ++c) {
    for (const GripSetup& g : spec.characters[c].grips) {
      if (!(g.start <= g.end)) {
        return Error{"cannot set up the simulation", spec.characters[c].name,
                     "a grip must start before it ends"};
      }
      ws.grips.push_back(physics::GripSpec{.character = static_cast<int>(c),
                                           .body = g.body,
                                           .anchor_l = g.anchor_l,
                                           .target_w = g.target_w,
                                           .active = g.HoldsAt(0)});
    }
  }
  for (const AimedLaunch& a : spec.aimed_launches) {
    if (a.object < 0 || a.object >= static_cast<int>(ws.objects.size()) ||
        !ws.objects[a.object].dynamic || a.character < 0 ||
        a.character >= static_cast<int>(spec.characters.size()) || !(a.speed > 0)) {
      return Error{"cannot set up the simulation", "launch",
                   "an aimed launch needs a dynamic object, a character and a speed > 0"};
    }
  }
  auto world = physics::World::Create(ws);
  if (!world) return world.error();

  Simulation sim(std::move(spec), std::move(*world));
  const int n = sim.num_characters();
  sim.metrics_.resize(n);
  sim.totals_.resize(n);
  sim.loop_displacements_.assign(n, Transform::Identity());
  for (int c = 0; c < n; ++c) {
    CharacterSetup& setup = sim.spec_.characters[c];
    sim.standing_heights_.push_back(anim::StandingPelvisHeight(setup.body));
    // a looping motion carries its travel over from cycle to cycle, its seam blended
    if (setup.loop && setup.motion.num_frames > 2) {
      sim.loop_displacements_[c] = anim::MakeLoopable(setup.motion, setup.body.bodies[0].joint);
    }
    // the virtual support of the airborne rule holds no longer than the motion flies
    if (setup.controller == ControllerKind::kKd && !setup.kd.max_unsupported_time) {
      const double flight = anim::DetectFootContacts(setup.body, setup.motion, kFootContactHeight)
                                .LongestFlight(setup.motion.frame_rate);
      setup.kd.max_unsupported_time = std::min(flight, kLongestFlight) + kUnsupportedMargin;
    }
  }
  sim.targets_.resize(n);
  sim.tracks_.resize(n);
  sim.external_.resize(n);
  sim.controlled_.resize(n);
  sim.base_targets_.resize(n);
  sim.base_times_.assign(n, std::numeric_limits<double>::quiet_NaN());
  sim.states_.resize(n);
  sim.touching_.resize(n);
  sim.touched_.resize(n);
  sim.fallen_.assign(n, false);
  sim.falls_by_target_.assign(n, true);
  sim.controller_names_.assign(n, {});
  sim.aimed_done_.assign(sim.spec_.aimed_launches.size(), false);
  // the world's grips are the characters' in order (see the WorldSpec above)
  for (int c = 0, g = 0; c < n; ++c) {
    sim.first_grip_.push_back(g);
    g += static_cast<int>(sim.spec_.characters[c].grips.size());
  }
  for (int c = 0; c < n; ++c) {
    const CharacterSetup& setup = sim.spec_.characters[c];
    sim.controllers_.emplace_back();
    if (setup.controller == ControllerKind::kKd) {
      KdParams kd = setup.kd;
      kd.timestep = sim.spec_.timestep;
      sim.controllers_.back().emplace(setup.body, kd);
    }
    sim.last_touch_.emplace_back(setup.body.num_bodies(), -std::numeric_limits<double>::infinity());
    sim.last_support_.push_back(sim.last_touch_.back());
    // start on the motion, moving as it moves there: the same track the steps follow, so the
    // first step's target continues the start's velocities
    sim.tracks_[c].Sample(setup.body, setup.motion, sim.MotionTime(c, 0), sim.targets_[c]);
    sim.world_.SetKinematicTarget(c, sim.targets_[c]);
    sim.world_.SetCharacterState(c, sim.targets_[c]);
    sim.world_.SetKinematic(c, setup.controller == ControllerKind::kKinematic);
  }
  for (int c = 0; c < n; ++c) {
    sim.world_.GetCharacterState(c, sim.states_[c]);
    sim.Measure(c, sim.world_.Contacts());
  }
  return sim;
}

double Simulation::MotionTime(int c, double t) const {
  const CharacterSetup& setup = spec_.characters[c];
  const double duration = setup.motion.duration();
  double m = setup.start + t;
  if (setup.loop && duration > 0) m = std::fmod(m, duration);
  return std::clamp(m, 0.0, duration);
}

int Simulation::MotionCycle(int c, double t) const {
  const CharacterSetup& setup = spec_.characters[c];
  const double duration = setup.motion.duration();
  if (!setup.loop || !(duration > 0)) return 0;
  return std::max(0, static_cast<int>(std::floor((setup.start + t) / duration)));
}

Transform Simulation::CycleDisplacement(int c, double t) const {
  return anim::RepeatDisplacement(loop_displacements_[c], MotionCycle(c, t));
}

StepHook& Simulation::AddHook(std::unique_ptr<StepHook> hook) {
  TANDEM_ASSERT(hook != nullptr, "a hook");
  hooks_.push_back(std::move(hook));
  return *hooks_.back();
}

void Simulation::SetDynamic(int c, bool dynamic) {
  TANDEM_ASSERT(controllers_[c].has_value(), "a KD character");
  if (dynamic == !world_.kinematic(c)) return;
  if (dynamic) {
    controllers_[c].emplace(spec_.characters[c].body, controllers_[c]->params());
    // the last step's touch goes on: the impulse it gave is kept
    world_.KeepStruckVelocities(c);
  }
  world_.SetKinematic(c, !dynamic);
}

void Simulation::Step() {
  for (const auto& hook : hooks_) hook->BeforeStep(*this);
  const double t_next = world_.time() + spec_.timestep;

  // aimed launches that are due
  for (std::size_t i = 0; i < spec_.aimed_launches.size(); ++i) {
    const AimedLaunch& a = spec_.aimed_launches[i];
    if (aimed_done_[i] || a.time > world_.time() + 0.5 * spec_.timestep) continue;
    aimed_done_[i] = true;
    const int b = spec_.characters[a.character].body.segment_to_body[static_cast<int>(a.segment)];
    if (b >= 0) Throw(a.object, a.character, b, a.from, a.speed);
  }

  // grips take hold and let go on their schedule
  for (int c = 0; c < num_characters(); ++c) {
    const std::vector<GripSetup>& grips = spec_.characters[c].grips;
    for (std::size_t g = 0; g < grips.size(); ++g) {
      const int grip = first_grip_[c] + static_cast<int>(g);
      const bool holds = grips[g].HoldsAt(t_next);
      if (holds != world_.grip_active(grip)) world_.SetGrip(grip, holds);
    }
  }

  // the contacts of the last step (a launch above changes no contact)
  const std::span<const physics::Contact> contacts = world_.Contacts();
  for (int c = 0; c < num_characters(); ++c) {
    if (controlled_[c]) {
      targets_[c] = *controlled_[c];
    } else {
      targets_[c] = BaseTarget(c);
    }
    world_.SetKinematicTarget(c, targets_[c]);
    if (controllers_[c] && !world_.kinematic(c)) {
      controllers_[c]->Apply(world_, c, states_[c], targets_[c], contacts);
    }
  }
  world_.Step();

  for (const physics::WorldEvent& e : world_.TakeEvents()) {
    const bool launch = e.kind == physics::WorldEvent::Kind::kLaunch;
    events_.push_back({launch ? EventKind::kLaunch : EventKind::kDivergence, e.time,
                       launch ? spec_.objects[e.index].name : spec_.characters[e.index].name,
                       e.detail});
    if (launch) {
      events_.back().fields.push_back(
          {"speed_m_s", world_.ObjectVelocity(static_cast<int>(e.index)).norm()});
    }
  }
  for (int c = 0; c < num_characters(); ++c) {
    world_.GetCharacterState(c, states_[c]);
    Measure(c, world_.Contacts());
  }
  for (const auto& hook : hooks_) hook->AfterStep(*this);
}

void Simulation::Throw(int object, int c, int b, const Vec3& from, double speed) {
  TANDEM_ASSERT(object >= 0 && object < static_cast<int>(spec_.objects.size()) &&
                    spec_.objects[object].dynamic && speed > 0,
                "a throw needs a dynamic object and a speed > 0");
  const physics::CharacterState& s = states_[c];
  const anim::BodyModel& body = spec_.characters[c].body;
  const auto at = [&](anim::Segment seg) {
    return s.bodies.bodies_w[body.segment_to_body[static_cast<int>(seg)]].translation;
  };
  Vec3 left = at(anim::Segment::kThighLeft) - at(anim::Segment::kThighRight);
  left.z() = 0;
  left = left.norm() > 1e-6 ? Vec3(left.normalized()) : Vec3::UnitY();
  const Vec3 forward = left.cross(Vec3::UnitZ());
  const Vec3 aim = s.com_positions_w[b];
  const Vec3 start = aim + from.x() * forward + from.y() * left + from.z() * Vec3::UnitZ();
  // a ballistic throw at the body where it will be: fixed-point on the flight time, since the
  // lead and the gravity drop change the distance
  double flight = std::max((start - aim).norm(), 0.05) / speed;
  Vec3 velocity = Vec3::Zero();
  for (int k = 0; k < 8; ++k) {
    const Vec3 hit = aim + s.bodies.linear_velocities_w[b] * flight;
    velocity = (hit - start) / flight - 0.5 * spec_.gravity * flight;
    flight *= velocity.norm() / speed;
  }
  world_.LaunchObject(object, start, velocity);
}

void Simulation::SetExternalTarget(int c, const physics::KinematicState& target) {
  TANDEM_ASSERT(static_cast<int>(target.bodies_w.size()) == spec_.characters[c].body.num_bodies(),
                "external target does not match the character");
  external_[c] = target;
}

void Simulation::ClearExternalTarget(int c) { external_[c].reset(); }

void Simulation::SetControllerTarget(int c, const physics::KinematicState& target) {
  TANDEM_ASSERT(static_cast<int>(target.bodies_w.size()) == spec_.characters[c].body.num_bodies(),
                "controller target does not match the character");
  controlled_[c] = target;
}

const physics::KinematicState& Simulation::BaseTarget(int c) {
  const double t_next = world_.time() + spec_.timestep;
  if (base_times_[c] == t_next) return base_targets_[c];
  base_times_[c] = t_next;
  physics::KinematicState& target = base_targets_[c];
  if (external_[c]) {
    target = *external_[c];
    return target;
  }
  const CharacterSetup& setup = spec_.characters[c];
  tracks_[c].Sample(setup.body, setup.motion, MotionTime(c, t_next), target);
  if (setup.loop) {
    if (const int cycle = MotionCycle(c, t_next); cycle > 0) {
      physics::MoveKinematicState(anim::RepeatDisplacement(loop_displacements_[c], cycle), target);
    }
  } else if (setup.start + t_next > setup.motion.duration() + 0.5 * spec_.timestep) {
    physics::StopKinematicState(target);
    if (totals_[c].motion_end_time < 0) {
      totals_[c].motion_end_time = t_next;
      events_.push_back(
          {EventKind::kMotionEnd,
           t_next,
           setup.name,
           fmt::format("the motion ({:.2f} s from {:.2f} s) ended: its last pose is held",
                       setup.motion.duration() - setup.start, setup.start),
           {{"duration_s", setup.motion.duration() - setup.start}}});
    }
  }
  return target;
}

void Simulation::SetMotionFrame(int c, int frame, const anim::Pose& pose) {
  anim::Motion& motion = spec_.characters[c].motion;
  TANDEM_ASSERT(frame >= 0 && frame < motion.num_frames && pose.num_joints() == motion.num_joints(),
                "a frame of the character's motion");
  const int nj = motion.num_joints();
  std::copy(pose.translations.begin(), pose.translations.end(),
            motion.translations.begin() + static_cast<std::ptrdiff_t>(frame) * nj);
  std::copy(pose.rotations.begin(), pose.rotations.end(),
            motion.rotations.begin() + static_cast<std::ptrdiff_t>(frame) * nj);
  // the track caches the bodies of the frames around the motion time: samples them anew
  tracks_[c] = physics::KinematicTrack{};
}

bool Simulation::touching_support(int c, int b) const {
  return world_.time() - last_support_[c][b] <= kContactGap;
}

void TouchingEffectors(const Simulation& sim, int c, std::span<const anim::Segment> effectors,
                       std::vector<std::uint8_t>& out) {
  const anim::BodyModel& body = sim.spec().characters[c].body;
  out.resize(effectors.size());
  for (std::size_t e = 0; e < effectors.size(); ++e) {
    const int b = body.segment_to_body[static_cast<int>(effectors[e])];
    out[e] = b >= 0 && sim.touching_support(c, b);
  }
}

void Simulation::SetKdParams(int c, KdParams params) {
  CharacterSetup& setup = spec_.characters[c];
  params.timestep = spec_.timestep;
  setup.kd = params;
  if (controllers_[c]) controllers_[c].emplace(setup.body, params);
}

const KdParams* Simulation::kd_params(int c) const {
  return controllers_[c] ? &spec_.characters[c].kd : nullptr;
}

void Simulation::Measure(int c, std::span<const physics::Contact> contacts) {
  const CharacterSetup& setup = spec_.characters[c];
  const anim::BodyModel& body = setup.body;
  const physics::CharacterState& s = states_[c];
  const physics::KinematicState& target = targets_[c];
  CharacterMetrics& m = metrics_[c];
  const int n = body.num_bodies();
  double sum = 0;
  m.tracking_error_max = 0;
  m.body_errors.resize(n);
  for (int b = 0; b < n; ++b) {
    const double e = (s.com_positions_w[b] - target.bodies_w[b].Apply(body.bodies[b].com)).norm();
    m.body_errors[b] = e;
    sum += e;
    m.tracking_error_max = std::max(m.tracking_error_max, e);
  }
  m.tracking_error_mean = sum / n;
  m.root_height = s.bodies.bodies_w[0].translation.z();
  m.target_root_height = target.bodies_w[0].translation.z();
  m.kinetic_energy = s.kinetic_energy;
  m.target_kinetic_energy = world_.KineticEnergy(c, target);
  m.grip_errors.resize(setup.grips.size());
  m.grip_distances.resize(setup.grips.size());
  for (std::size_t g = 0; g < setup.grips.size(); ++g) {
    const int grip = first_grip_[c] + static_cast<int>(g);
    m.grip_distances[g] = world_.GripError(grip);
    m.grip_errors[g] =
        world_.grip_active(grip) ? m.grip_distances[g] : std::numeric_limits<double>::quiet_NaN();
  }
  m.contacts = static_cast<int>(std::count_if(
      contacts.begin(), contacts.end(), [&](const auto& k) { return InvolvesCharacter(k, c); }));
  if (world_.kinematic(c)) {
    m.y.assign(n, 1.0);
  } else if (controllers_[c]) {
    const auto y = controllers_[c]->y();
    m.y.assign(y.begin(), y.end());
  } else {
    m.y.assign(n, 0.0);
  }
  // what holds it up besides its joints and contacts: the servos and the grips
  const bool kinematic = world_.kinematic(c);
  m.residual_force.setZero();
  m.residual_torque.setZero();
  if (controllers_[c] && !kinematic) {
    m.residual_force = controllers_[c]->residual_force();
    m.residual_torque = controllers_[c]->residual_torque();
  }
  m.grip_force.setZero();
  bool gripped = false;
  for (std::size_t g = 0; g < setup.grips.size(); ++g) {
    const int grip = first_grip_[c] + static_cast<int>(g);
    if (!world_.grip_active(grip)) continue;
    gripped = true;
    const Vec3 f = world_.GripForce(grip);
    m.grip_force += f;
    m.residual_force += f;
    m.residual_torque += (world_.GripPoint(grip) - s.com).cross(f);
  }

  // contacts begun, per body
  std::vector<bool>& touching = touching_[c];
  std::vector<physics::ContactSide>& with = touched_[c];
  touching.assign(n, false);
  with.resize(n);
  bool supported = gripped;
  std::array<bool, kNumTrunkParts> trunk_down{};
  for (const physics::Contact& k : contacts) {
    for (const auto& [self, other, up] :
         {std::tuple{k.a, k.b, Vec3(-k.normal_w)}, {k.b, k.a, Vec3(k.normal_w)}}) {
      if (self.kind != physics::ContactSide::Kind::kCharacter || self.index != c) continue;
      touching[self.body] = true;
      with[self.body] = other;
      if (!IsSupport(other, world_.spec())) continue;
      last_support_[c][self.body] = world_.time();
      supported = true;
      // lying on something (up: the contact's normal into this body): a bar the head hits or a
      // wall the back leans on is not the ground
      if (up.z() < kLyingNormal) continue;
      for (int i = 0; i < kNumTrunkParts; ++i) {
        trunk_down[i] =
            trunk_down[i] || self.body == body.segment_to_body[static_cast<int>(kTrunkParts[i])];
      }
    }
  }
  m.supported = supported && !kinematic;
  m.unsupported_time = m.supported || kinematic ? 0.0 : m.unsupported_time + spec_.timestep;

  // the feet: the simulated ones on the ground, the target's on its floor
  for (int side = 0; side < 2; ++side) {
    const int b = body.segment_to_body[static_cast<int>(side == 0 ? anim::Segment::kFootLeft
                                                                  : anim::Segment::kFootRight)];
    m.foot_height[side] = anim::LowestPoint(body.bodies[b], s.bodies.bodies_w[b]);
    m.target_foot_height[side] = anim::LowestPoint(body.bodies[b], target.bodies_w[b]);
    m.foot_contact[side] = m.foot_height[side] <= kFootContactHeight;
    m.foot_touch[side] = world_.time() - last_support_[c][b] <= kFootTouchHold;
    m.target_foot_contact[side] = m.target_foot_height[side] <= kFootContactHeight;
  }
  const auto name = [&](const physics::ContactSide& other) -> std::string {
    switch (other.kind) {
      case physics::ContactSide::Kind::kObject:
        return spec_.objects[other.index].name;
      case physics::ContactSide::Kind::kCharacter:
        return spec_.characters[other.index].name + ":" +
               spec_.characters[other.index].body.bodies[other.body].name;
      case physics::ContactSide::Kind::kGround:
        break;
    }
    return "ground";
  };
  for (int b = 0; b < n; ++b) {
    if (!touching[b]) continue;
    if (world_.time() - last_touch_[c][b] > kContactGap) {
      std::string other = name(with[b]);
      events_.push_back({EventKind::kContactBegin,
                         world_.time(),
                         setup.name,
                         fmt::format("{} touches {}", body.bodies[b].name, other),
                         {{"body", body.bodies[b].name}, {"other", std::move(other)}}});
    }
    last_touch_[c][b] = world_.time();
  }
  // down while the target is up: the pelvis low, or the trunk or head on the ground where the
  // target's is not near it
  const double standing = standing_heights_[c];
  const bool target_up = !falls_by_target_[c] || m.target_root_height >= 0.6 * standing;
  bool trunk_on_ground = false;
  for (int i = 0; i < kNumTrunkParts; ++i) {
    const int b = body.segment_to_body[static_cast<int>(kTrunkParts[i])];
    trunk_on_ground = trunk_on_ground ||
                      (b >= 0 && trunk_down[i] &&
                       (!falls_by_target_[c] ||
                        anim::LowestPoint(body.bodies[b], target.bodies_w[b]) > kTrunkClearance));
  }
  m.fallen = target_up && (m.root_height < 0.5 * standing || trunk_on_ground);
  if (m.fallen && !fallen_[c]) {
    events_.push_back(
        {EventKind::kFall,
         world_.time(),
         setup.name,
         fmt::format("pelvis at {:.2f} m, target at {:.2f} m{}", m.root_height,
                     m.target_root_height, trunk_on_ground ? ", the trunk on the ground" : ""),
         {{"pelvis_height_m", m.root_height}, {"target_height_m", m.target_root_height}}});
  }
  fallen_[c] = fallen_[c] || m.fallen;
  m.has_fallen = fallen_[c];

  // the run's sums
  CharacterTotals& total = totals_[c];
  if (world_.time() > 0) {
    const double dt = spec_.timestep;
    ++total.steps;
    total.time += dt;
    const double residual = m.residual_force.norm();
    total.residual_impulse += residual * dt;
    total.residual_force_max = std::max(total.residual_force_max, residual);
    total.grip_impulse += m.grip_force.norm() * dt;
    if (!m.supported && !kinematic) total.unsupported_time += dt;
    total.longest_unsupported = std::max(total.longest_unsupported, m.unsupported_time);
    if (controllers_[c] && !kinematic && controllers_[c]->released()) {
      if (total.released_time == 0) {
        events_.push_back({EventKind::kUnsupported,
                           world_.time(),
                           setup.name,
                           fmt::format("touched nothing for {:.2f} s, longer than its motion "
                                       "flies: left to physics",
                                       controllers_[c]->unsupported_time()),
                           {{"unsupported_s", controllers_[c]->unsupported_time()}}});
      }
      total.released_time += dt;
    }
    for (int side = 0; side < 2; ++side) {
      if (!m.target_foot_contact[side]) continue;
      ++total.target_stance_steps[side];
      total.stance_contact_steps[side] += m.foot_contact[side];
      total.stance_touch_steps[side] += m.foot_touch[side];
      total.stance_close_steps[side] += m.foot_height[side] <= 0.01;
      total.stance_height_sum[side] += m.foot_height[side];
      total.stance_height_max[side] = std::max(total.stance_height_max[side], m.foot_height[side]);
    }
  }
}

anim::Pose Simulation::SimulatedPose(int c) const {
  const CharacterSetup& setup = spec_.characters[c];
  const physics::CharacterState& s = states_[c];
  const anim::Pose reference = anim::SampleMotion(setup.motion, MotionTime(c, world_.time()));
  return anim::PoseFromBodies(setup.body, setup.motion.skeleton, s.bodies.bodies_w, reference);
}

anim::Pose Simulation::TargetPose(int c) const {
  const CharacterSetup& setup = spec_.characters[c];
  return anim::SampleMotion(setup.motion, MotionTime(c, world_.time()));
}

std::vector<SimulationEvent> Simulation::TakeEvents() { return std::exchange(events_, {}); }

}  // namespace tandem::control
