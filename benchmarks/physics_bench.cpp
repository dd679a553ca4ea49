// Physics and KD-control benchmarks, all in one binary so that the ratios come from one run.
// Every step is 1 ms; the character is the body model of cmu_07_01_walk (../shared/data/mocap),
// the peer is the control suite's CMU humanoid (../shared/anchors, loaded with a floor and a free
// root added at run time, never copied into the project).
//
//   RawMjStep/tandem/walk_replay   mj_step of our generated model (loaded by us from
//                                  World::ModelXml) in the states the KD pipeline visits while
//                                  walking: each step starts from the next recorded state
//   RawMjStep/tandem/standing      mj_step from a captured pose standing on the floor, no
//                                  control: 200 steps to settle, then windows of 100 steps that
//                                  each restart from the settled state
//   RawMjStep/cmu_humanoid/standing  the same method on the control suite's humanoid
//   Pipeline/kd_alpha0.5, Pipeline/kd_y1   control::Simulation::Step (target sampling + KD
//                                  loads + world step + metrics), support rule or y = 1
//   Loop/kd_alpha0.5               the same without the metrics (Contacts, SampleKinematicState,
//                                  SetKinematicTarget, KdController::Apply, World::Step), with a
//                                  per-phase breakdown in the counters (us per step)
//   Part/<function>                single calls on a frozen walking state; World::Create/N in ms
//   Scaling/pipeline/N, Scaling/raw/N   N characters 2 m apart in one world
//   Parallel/pipeline/threads:T    T threads, one single-character Simulation each (real time)
//
// Times are per step (per call for Part/); items are character-steps.
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "mocap_data.h"
#include "tandem/anim/body_model.h"
#include "tandem/anim/kinematics.h"
#include "tandem/anim/sampling.h"
#include "tandem/control/kd_controller.h"
#include "tandem/control/simulation.h"
#include "tandem/io/bvh.h"
#include "tandem/io/file.h"
#include "tandem/physics/world.h"

namespace {

namespace fs = std::filesystem;
using tandem::Quat;
using tandem::Transform;
using tandem::Vec3;
namespace anim = tandem::anim;
namespace control = tandem::control;
namespace physics = tandem::physics;

constexpr double kTimestep = 0.001;  // [s]
constexpr double kStart = 0.2;       // [s] motion time at simulation time 0
constexpr double kSpacing = 2.0;     // [m] between characters

[[noreturn]] void Die(const std::string& message) {
  std::fprintf(stderr, "physics_bench: %s\n", message.c_str());
  std::exit(1);
}

// ---------------------------------------------------------------------------------------------
// The capture, prepared as `tandem run` prepares it (apps/character.cpp): leading pose frames
// cut, the body model built from the clip, the motion placed on the floor.

struct Capture {
  anim::Motion motion;  // as read, leading pose frames removed
  anim::BodyModel body;
};

const Capture& Walk() {
  static const Capture capture = [] {
    const fs::path path = tandem::testing::MocapDir() / "cmu_07_01_walk.bvh";
    auto clip = tandem::io::ReadBvh(path);
    if (!clip) Die(clip.error().message());
    anim::Motion motion = std::move(clip->motion);
    const int leading = anim::LeadingPoseFrames(motion);
    if (leading > 0) {
      motion = anim::ExtractRange(motion, leading / motion.frame_rate, motion.duration());
    }
    auto body = anim::BuildBodyModel(motion);
    if (!body) Die(body.error().message());
    return Capture{std::move(motion), std::move(*body)};
  }();
  return capture;
}

// Character i of a scene, placed kSpacing * i to the side.
anim::Motion PlacedWalk(int i) {
  return control::PlaceMotion(Walk().motion, Walk().body, 0.0, Vec3(0, kSpacing * i, 0));
}

control::SimulationSpec PipelineSpec(int characters, const control::KdParams& kd) {
  control::SimulationSpec spec{.timestep = kTimestep};
  for (int i = 0; i < characters; ++i) {
    spec.characters.push_back(control::CharacterSetup{.name = fmt::format("actor{}", i),
                                                      .motion = PlacedWalk(i),
                                                      .body = Walk().body,
                                                      .start = kStart,
                                                      .controller = control::ControllerKind::kKd,
                                                      .kd = kd});
  }
  return spec;
}

control::KdParams KdSupport() { return control::KdParams{}; }  // alpha 0.5, smoothed
control::KdParams KdFixedOne() {
  control::KdParams kd;
  kd.fixed_y = 1.0;
  return kd;
}

// Simulation time after which a run starts over (the clip is 2.6 s; looping would teleport the
// target from the last pose to the first).
double Horizon() { return Walk().motion.duration() - kStart - 0.05; }

// ---------------------------------------------------------------------------------------------
// MuJoCo directly, for the raw steps.

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

std::mutex& MujocoLoadMutex() {
  static std::mutex mutex;
  return mutex;
}

ModelPtr LoadModel(const std::string& xml) {
  std::lock_guard lock(MujocoLoadMutex());
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* kFile = "bench_model.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), kFile, static_cast<int>(xml.size())) != 0) Die("VFS full");
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), kFile)], xml.data(), xml.size());
  char error[1024] = "";
  ModelPtr model(mj_loadXML(kFile, vfs.get(), error, sizeof(error)));
  mj_deleteVFS(vfs.get());
  if (!model) Die(fmt::format("mj_loadXML: {}", error));
  return model;
}

// qpos/qvel addresses of every body's joint, per character of a world, in a model loaded from
// that world's XML.
struct JointAddress {
  anim::BodyJointKind kind;
  int qpos;
  int dof;
};
std::vector<std::vector<JointAddress>> MapCharacters(const mjModel* m,
                                                     const physics::WorldSpec& spec) {
  std::vector<std::vector<JointAddress>> out;
  for (const physics::CharacterSpec& c : spec.characters) {
    auto& joints = out.emplace_back();
    for (const anim::Body& body : c.body.bodies) {
      const std::string name = c.name + "/" + body.name;
      const int j = mj_name2id(m, mjOBJ_JOINT, name.c_str());
      if (j < 0) Die("no joint " + name);
      joints.push_back({body.kind, m->jnt_qposadr[j], m->jnt_dofadr[j]});
    }
  }
  return out;
}

// Writes a world's character states into qpos/qvel of our own copy of its model, through the
// public World API (the inverse of what World does internally).
void CopyState(const physics::World& world, const std::vector<std::vector<JointAddress>>& map,
               mjtNum* qpos, mjtNum* qvel) {
  for (int c = 0; c < world.num_characters(); ++c) {
    const physics::CharacterState cs = world.GetCharacterState(c);
    const physics::JointState js = world.GetJointState(c);
    const anim::BodyModel& bm = world.spec().characters[c].body;
    for (int b = 0; b < bm.num_bodies(); ++b) {
      const JointAddress& a = map[c][b];
      const anim::Body& body = bm.bodies[b];
      switch (a.kind) {
        case anim::BodyJointKind::kFree: {
          const Transform& t = cs.bodies.bodies_w[b];
          const Quat q = t.rotation.normalized();
          const Vec3 w_local = q.conjugate() * cs.bodies.angular_velocities_w[b];
          for (int k = 0; k < 3; ++k) {
            qpos[a.qpos + k] = t.translation[k];
            qvel[a.dof + k] = cs.bodies.linear_velocities_w[b][k];
            qvel[a.dof + 3 + k] = w_local[k];
          }
          qpos[a.qpos + 3] = q.w();
          qpos[a.qpos + 4] = q.x();
          qpos[a.qpos + 5] = q.y();
          qpos[a.qpos + 6] = q.z();
          break;
        }
        case anim::BodyJointKind::kBall: {
          const Quat q = (body.rotation_in_parent.conjugate() * js.rotations[b]).normalized();
          qpos[a.qpos] = q.w();
          qpos[a.qpos + 1] = q.x();
          qpos[a.qpos + 2] = q.y();
          qpos[a.qpos + 3] = q.z();
          for (int k = 0; k < 3; ++k) qvel[a.dof + k] = js.velocities[b][k];
          break;
        }
        case anim::BodyJointKind::kHinge:
          qpos[a.qpos] = js.hinge_angles[b];
          qvel[a.dof] = js.velocities[b].dot(body.hinge_axis);
          break;
      }
    }
  }
}

// Checks that our copy puts the bodies where the world has them, to `tolerance` [m]. After
// World::Step the world's body transforms are those mj_step computed before integrating (one
// step old) while its joint state is the new one, so a copy then is off by up to one step.
void CheckCopy(const physics::World& world, const mjModel* m, mjData* d, double tolerance) {
  mj_forward(m, d);
  for (int c = 0; c < world.num_characters(); ++c) {
    const physics::CharacterState cs = world.GetCharacterState(c);
    const anim::BodyModel& bm = world.spec().characters[c].body;
    for (int b = 0; b < bm.num_bodies(); ++b) {
      const std::string name = world.spec().characters[c].name + "/" + bm.bodies[b].name;
      const int id = mj_name2id(m, mjOBJ_BODY, name.c_str());
      const Vec3 ours(d->xpos[3 * id], d->xpos[3 * id + 1], d->xpos[3 * id + 2]);
      if ((ours - cs.bodies.bodies_w[b].translation).norm() > tolerance) {
        Die(fmt::format("state copy mismatch at {}: {} m", name,
                        (ours - cs.bodies.bodies_w[b].translation).norm()));
      }
    }
  }
}

// States of an N-character KD pipeline run, to replay with raw mj_step.
struct Recording {
  std::string error;  // set when the world cannot be built
  std::string xml;
  double mjdata_mb = 0;  // [MB] the size of the world's mjData buffer
  ModelPtr m;            // the world's model loaded by us, for the replay
  DataPtr d;
  int nq = 0, nv = 0, steps = 0;
  std::vector<mjtNum> qpos, qvel;  // (steps * nq), (steps * nv)
};

Recording Record(int characters, int steps, int warmup) {
  Recording r;
  auto sim = control::Simulation::Create(PipelineSpec(characters, KdSupport()));
  if (!sim) {
    r.error = sim.error().message();
    return r;
  }
  r.xml = sim->world().ModelXml();
  r.m = LoadModel(r.xml);
  r.d.reset(mj_makeData(r.m.get()));
  if (!r.d) Die("mj_makeData failed");
  const mjModel* m = r.m.get();
  mjData* d = r.d.get();
  r.mjdata_mb = d->nbuffer / 1e6;
  const auto map = MapCharacters(m, sim->world().spec());
  r.nq = m->nq;
  r.nv = m->nv;
  r.steps = steps;
  for (int i = 0; i < warmup; ++i) sim->Step();
  for (int i = 0; i < steps; ++i) {
    sim->Step();
    CopyState(sim->world(), map, d->qpos, d->qvel);
    if (i == 0) CheckCopy(sim->world(), m, d, 0.005);
    r.qpos.insert(r.qpos.end(), d->qpos, d->qpos + m->nq);
    r.qvel.insert(r.qvel.end(), d->qvel, d->qvel + m->nv);
  }
  return r;
}

void ReleaseCaches();

// One at a time (the benchmarks of one N run back to back): a world of N characters holds
// (480 + 1280 N)^2 * 12 bytes of MuJoCo 2.2 constraint buffers (1.4 GB at N = 8).
std::optional<std::pair<int, Recording>>& RecordingCache() {
  static std::optional<std::pair<int, Recording>> cache;
  return cache;
}

Recording& CachedRecording(int characters) {
  auto& cache = RecordingCache();
  if (!cache || cache->first != characters) {
    ReleaseCaches();
    const int steps = characters == 1 ? 2000 : 200;
    cache.emplace(characters, Record(characters, steps, 100));
  }
  return cache->second;
}

void ReplaySteps(benchmark::State& state, Recording& r, int characters) {
  if (!r.error.empty()) {
    state.SkipWithError(r.error.c_str());
    return;
  }
  const mjModel* m = r.m.get();
  mjData* d = r.d.get();
  std::int64_t contacts = 0;
  int k = 0;
  for (auto _ : state) {
    std::memcpy(d->qpos, r.qpos.data() + static_cast<std::size_t>(k) * r.nq, sizeof(mjtNum) * r.nq);
    std::memcpy(d->qvel, r.qvel.data() + static_cast<std::size_t>(k) * r.nv, sizeof(mjtNum) * r.nv);
    mj_step(m, d);
    contacts += d->ncon;
    if (++k == r.steps) k = 0;
  }
  state.SetItemsProcessed(state.iterations() * characters);
  state.counters["characters"] = characters;
  state.counters["contacts"] =
      benchmark::Counter(static_cast<double>(contacts), benchmark::Counter::kAvgIterations);
  state.counters["nv"] = m->nv;
  state.counters["mjdata_MB"] = r.mjdata_mb;
}

// Steps from a settled state in windows of `window` steps that each restart from it.
void WindowedSteps(benchmark::State& state, const mjModel* m, mjData* d, int window) {
  for (int i = 0; i < 200; ++i) mj_step(m, d);
  const std::vector<mjtNum> qpos(d->qpos, d->qpos + m->nq), qvel(d->qvel, d->qvel + m->nv),
      warm(d->qacc_warmstart, d->qacc_warmstart + m->nv);
  const double t0 = d->time;
  std::int64_t contacts = 0;
  int k = 0;
  for (auto _ : state) {
    if (k++ == window) {
      k = 1;
      std::copy(qpos.begin(), qpos.end(), d->qpos);
      std::copy(qvel.begin(), qvel.end(), d->qvel);
      std::copy(warm.begin(), warm.end(), d->qacc_warmstart);
      d->time = t0;
    }
    mj_step(m, d);
    contacts += d->ncon;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["characters"] = 1;
  state.counters["contacts"] =
      benchmark::Counter(static_cast<double>(contacts), benchmark::Counter::kAvgIterations);
  state.counters["nv"] = m->nv;
}

// World::Step of a limp character held by its left hand (`grip`) or not, its lowest point `lift`
// [m] above the floor: in the air (no contacts: without the grip MuJoCo skips its constraint
// solver), or on its feet (contacts: the solver runs either way, and the grip adds 3 rows to it).
// Windows of 100 steps from the same state (0.1 s: the body neither lands nor collapses).
void BM_WorldStepGrip(benchmark::State& state, double lift, bool grip) {
  physics::WorldSpec spec;
  spec.characters.push_back(physics::CharacterSpec{.name = "actor0", .body = Walk().body});
  physics::KinematicState pose = physics::SampleKinematicState(Walk().body, PlacedWalk(0), 1.0);
  // `lift` is the height of the body's lowest point (0: standing on the floor, a millimetre in)
  double lowest = INFINITY;
  for (int b = 0; b < Walk().body.num_bodies(); ++b) {
    lowest = std::min(lowest, anim::LowestPoint(Walk().body.bodies[b], pose.bodies_w[b]));
  }
  for (Transform& t : pose.bodies_w) t.translation.z() += lift - lowest - 0.001;
  std::fill(pose.linear_velocities_w.begin(), pose.linear_velocities_w.end(), Vec3::Zero());
  std::fill(pose.angular_velocities_w.begin(), pose.angular_velocities_w.end(), Vec3::Zero());
  const int hand = Walk().body.segment_to_body[static_cast<int>(anim::Segment::kHandLeft)];
  if (grip) {
    spec.grips.push_back(physics::GripSpec{
        .character = 0, .body = hand, .target_w = pose.bodies_w[hand].translation});
  }
  auto world = physics::World::Create(spec);
  if (!world) Die(world.error().message());
  int k = 100;
  std::int64_t contacts = 0;
  for (auto _ : state) {
    if (k++ == 100) {
      state.PauseTiming();
      world->SetCharacterState(0, pose);
      state.ResumeTiming();
      k = 1;
    }
    world->Step();
    contacts += static_cast<std::int64_t>(world->Contacts().size());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["contacts"] =
      benchmark::Counter(static_cast<double>(contacts), benchmark::Counter::kAvgIterations);
}

void BM_RawTandemWalkReplay(benchmark::State& state) { ReplaySteps(state, CachedRecording(1), 1); }

void BM_RawTandemStanding(benchmark::State& state) {
  // the captured pose at 1.0 s, at rest, on the floor
  physics::WorldSpec spec;
  spec.characters.push_back(physics::CharacterSpec{.name = "actor0", .body = Walk().body});
  auto world = physics::World::Create(spec);
  if (!world) Die(world.error().message());
  physics::KinematicState pose = physics::SampleKinematicState(Walk().body, PlacedWalk(0), 1.0);
  std::fill(pose.linear_velocities_w.begin(), pose.linear_velocities_w.end(), Vec3::Zero());
  std::fill(pose.angular_velocities_w.begin(), pose.angular_velocities_w.end(), Vec3::Zero());
  world->SetCharacterState(0, pose);
  ModelPtr m = LoadModel(world->ModelXml());
  DataPtr d(mj_makeData(m.get()));
  CopyState(*world, MapCharacters(m.get(), world->spec()), d->qpos, d->qvel);
  CheckCopy(*world, m.get(), d.get(), 1e-6);
  WindowedSteps(state, m.get(), d.get(), 100);
}

// The control suite's CMU humanoid with a floor and a free root, 1 ms step.
std::string CmuHumanoidXml() {
  const fs::path path =
      tandem::testing::SourceDir() / ".." / "shared" / "anchors" / "humanoid_CMU_V2020.xml";
  auto text = tandem::io::ReadFile(path, std::size_t{1} << 24);
  if (!text) Die(text.error().message());
  std::string xml = std::move(*text);
  const auto insert_after = [&](const std::string& anchor, const std::string& what) {
    const auto at = xml.find(anchor);
    if (at == std::string::npos) Die("humanoid_CMU_V2020.xml: no " + anchor);
    xml.insert(at + anchor.size(), what);
  };
  insert_after("<body name=\"root\" childclass=\"humanoid\">",
               "\n      <freejoint name=\"root\"/>");
  insert_after("<worldbody>",
               "\n    <geom name=\"floor\" type=\"plane\" size=\"0 0 0.05\" condim=\"3\" "
               "friction=\"1 0.005 0.0001\"/>");
  insert_after("<compiler angle=\"radian\"/>", "\n  <option timestep=\"0.001\"/>");
  return xml;
}

// [m] The lowest point of the geoms of bodies other than the world.
double LowestGeomPoint(const mjModel* m, const mjData* d) {
  double lowest = INFINITY;
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] == 0) continue;
    const mjtNum* r = d->geom_xmat + 9 * g;  // row 2: world z of each local axis
    const mjtNum* s = m->geom_size + 3 * g;
    const double z = d->geom_xpos[3 * g + 2];
    double extent = 0;
    switch (m->geom_type[g]) {
      case mjGEOM_SPHERE:
        extent = s[0];
        break;
      case mjGEOM_CAPSULE:
        extent = std::abs(r[8]) * s[1] + s[0];
        break;
      case mjGEOM_BOX:
        extent = std::abs(r[6]) * s[0] + std::abs(r[7]) * s[1] + std::abs(r[8]) * s[2];
        break;
      case mjGEOM_ELLIPSOID:
        extent = std::hypot(r[6] * s[0], r[7] * s[1], r[8] * s[2]);
        break;
      default:
        extent = m->geom_rbound[g];
        break;
    }
    lowest = std::min(lowest, z - extent);
  }
  return lowest;
}

void BM_RawCmuHumanoid(benchmark::State& state) {
  ModelPtr m = LoadModel(CmuHumanoidXml());
  DataPtr d(mj_makeData(m.get()));
  // upright as dm_control stands it (cmu_humanoid.py: _UPRIGHT_QUAT), feet on the floor
  const Quat upright = Quat(0.859, 1.0, 1.0, 0.859).normalized();
  d->qpos[3] = upright.w();
  d->qpos[4] = upright.x();
  d->qpos[5] = upright.y();
  d->qpos[6] = upright.z();
  mj_forward(m.get(), d.get());
  d->qpos[2] -= LowestGeomPoint(m.get(), d.get());
  mj_forward(m.get(), d.get());
  state.counters["height_m"] = [&] {
    double top = -INFINITY;
    for (int b = 1; b < m->nbody; ++b) top = std::max(top, d->xpos[3 * b + 2]);
    return top;
  }();
  WindowedSteps(state, m.get(), d.get(), 100);
}

// ---------------------------------------------------------------------------------------------
// Our pipeline.

// A simulation that starts over before the clip ends; the restart is not timed.
class PipelineRun {
 public:
  PipelineRun(int characters, control::KdParams kd) : spec_(PipelineSpec(characters, kd)) {
    Restart();
  }
  const std::string& error() const { return error_; }
  control::Simulation& sim() { return *sim_; }
  void Step(benchmark::State& state) {
    if (sim_->time() > Horizon()) {
      state.PauseTiming();
      Restart();
      state.ResumeTiming();
    }
    sim_->Step();
  }

 private:
  void Restart() {
    sim_.reset();
    std::lock_guard lock(MujocoLoadMutex());
    auto sim = control::Simulation::Create(spec_);
    if (!sim) {
      error_ = sim.error().message();
      return;
    }
    sim_.emplace(std::move(*sim));
  }
  control::SimulationSpec spec_;
  std::string error_;
  std::optional<control::Simulation> sim_;
};

std::optional<std::pair<std::pair<int, bool>, std::unique_ptr<PipelineRun>>>& PipelineCache() {
  static std::optional<std::pair<std::pair<int, bool>, std::unique_ptr<PipelineRun>>> cache;
  return cache;
}

void ReleaseCaches() {
  PipelineCache().reset();
  RecordingCache().reset();
}

PipelineRun& CachedPipeline(int characters, bool fixed_y) {
  auto& cache = PipelineCache();
  const std::pair key{characters, fixed_y};
  if (!cache || cache->first != key) {
    ReleaseCaches();
    cache.emplace(key,
                  std::make_unique<PipelineRun>(characters, fixed_y ? KdFixedOne() : KdSupport()));
  }
  return *cache->second;
}

void PipelineCounters(benchmark::State& state, control::Simulation& sim, std::int64_t contacts,
                      std::int64_t feet) {
  const int n = sim.num_characters();
  double error = 0;
  int fallen = 0;
  for (int c = 0; c < n; ++c) {
    error += sim.metrics(c).tracking_error_mean;
    fallen += sim.metrics(c).has_fallen ? 1 : 0;
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.counters["characters"] = n;
  state.counters["contacts"] =
      benchmark::Counter(static_cast<double>(contacts), benchmark::Counter::kAvgIterations);
  // per character and step, the feet touching the ground (0 to 2): a walk stands on its feet
  state.counters["feet_down"] =
      benchmark::Counter(static_cast<double>(feet) / n, benchmark::Counter::kAvgIterations);
  state.counters["tracking_err_m"] = error / n;  // at the last step
  state.counters["fallen"] = fallen;
}

void BM_Pipeline(benchmark::State& state, int characters, bool fixed_y) {
  PipelineRun& run = CachedPipeline(characters, fixed_y);
  if (!run.error().empty()) {
    state.SkipWithError(run.error().c_str());
    return;
  }
  std::int64_t contacts = 0, feet = 0;
  for (auto _ : state) {
    run.Step(state);
    for (int c = 0; c < characters; ++c) {
      const control::CharacterMetrics& m = run.sim().metrics(c);
      contacts += m.contacts;
      feet += m.foot_touch[0] + m.foot_touch[1];
    }
  }
  PipelineCounters(state, run.sim(), contacts, feet);
}

// The pipeline of one character by hand, as Simulation::Step does it minus the measurements.
struct HandLoop {
  physics::World world;
  control::KdController kd;
  anim::Motion motion;
  physics::KinematicState target;
  physics::KinematicTrack track;
  physics::CharacterState state;

  static std::unique_ptr<HandLoop> Make(const control::KdParams& params) {
    physics::WorldSpec spec{.timestep = kTimestep};
    spec.characters.push_back(physics::CharacterSpec{.name = "actor0", .body = Walk().body});
    auto world = physics::World::Create(spec);
    if (!world) Die(world.error().message());
    control::KdParams p = params;
    p.timestep = kTimestep;
    auto loop = std::unique_ptr<HandLoop>(
        new HandLoop{std::move(*world), control::KdController(Walk().body, p), PlacedWalk(0), {}});
    loop->target = physics::SampleKinematicState(Walk().body, loop->motion, kStart);
    loop->world.SetKinematicTarget(0, loop->target);
    loop->world.SetCharacterState(0, loop->target);
    return loop;
  }
  double MotionTime() const { return std::min(kStart + world.time(), motion.duration()); }
};

using Clock = std::chrono::steady_clock;
double Us(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

void BM_LoopBreakdown(benchmark::State& state) {
  auto loop = HandLoop::Make(KdSupport());
  double contacts_us = 0, sample_us = 0, set_target_us = 0, apply_us = 0, step_us = 0;
  for (auto _ : state) {
    if (loop->world.time() > Horizon()) {
      state.PauseTiming();
      loop = HandLoop::Make(KdSupport());
      state.ResumeTiming();
    }
    const auto t0 = Clock::now();
    const auto contacts = loop->world.Contacts();
    loop->world.GetCharacterState(0, loop->state);
    const auto t1 = Clock::now();
    loop->track.Sample(Walk().body, loop->motion, loop->MotionTime() + kTimestep, loop->target);
    const auto t2 = Clock::now();
    loop->world.SetKinematicTarget(0, loop->target);
    const auto t3 = Clock::now();
    loop->kd.Apply(loop->world, 0, loop->state, loop->target, contacts);
    const auto t4 = Clock::now();
    loop->world.Step();
    const auto t5 = Clock::now();
    contacts_us += Us(t1 - t0);
    sample_us += Us(t2 - t1);
    set_target_us += Us(t3 - t2);
    apply_us += Us(t4 - t3);
    step_us += Us(t5 - t4);
  }
  state.SetItemsProcessed(state.iterations());
  const auto avg = [](double v) {
    return benchmark::Counter(v, benchmark::Counter::kAvgIterations);
  };
  state.counters["characters"] = 1;
  state.counters["contacts_us"] = avg(contacts_us);  // contacts and the state read
  state.counters["sample_us"] = avg(sample_us);
  state.counters["set_target_us"] = avg(set_target_us);
  state.counters["kd_apply_us"] = avg(apply_us);
  state.counters["world_step_us"] = avg(step_us);
}

// A frozen walking state (0.5 s into the walk under KD) for the single-call benchmarks.
HandLoop& Frozen() {
  static std::unique_ptr<HandLoop> loop = [] {
    auto l = HandLoop::Make(KdSupport());
    for (int i = 0; i < 500; ++i) {
      const auto contacts = l->world.Contacts();
      l->target =
          physics::SampleKinematicState(Walk().body, l->motion, l->MotionTime() + kTimestep);
      l->world.SetKinematicTarget(0, l->target);
      l->kd.Apply(l->world, 0, l->target, contacts);
      l->world.Step();
    }
    return l;
  }();
  return *loop;
}

void BM_PartGetCharacterState(benchmark::State& state) {
  const physics::World& world = Frozen().world;
  for (auto _ : state) {
    physics::CharacterState s = world.GetCharacterState(0);
    benchmark::DoNotOptimize(s.com);
  }
}
void BM_PartGetJointState(benchmark::State& state) {
  const physics::World& world = Frozen().world;
  for (auto _ : state) {
    physics::JointState s = world.GetJointState(0);
    benchmark::DoNotOptimize(s.rotations.data());
  }
}
void BM_PartContacts(benchmark::State& state) {
  const physics::World& world = Frozen().world;
  std::size_t n = 0;
  for (auto _ : state) {
    const auto c = world.Contacts();
    n = c.size();
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["contacts"] = static_cast<double>(n);
}
void BM_PartSampleKinematicState(benchmark::State& state) {
  HandLoop& l = Frozen();
  for (auto _ : state) {
    physics::KinematicState s = physics::SampleKinematicState(Walk().body, l.motion, 1.0);
    benchmark::DoNotOptimize(s.bodies_w.data());
  }
}
// One of SampleKinematicState's three passes: sample, FK of every joint, body transforms.
void BM_PartSampleFkOnce(benchmark::State& state) {
  HandLoop& l = Frozen();
  for (auto _ : state) {
    std::vector<Transform> b = anim::BodyTransforms(
        Walk().body, anim::ForwardKinematics(l.motion.skeleton, anim::SampleMotion(l.motion, 1.0)));
    benchmark::DoNotOptimize(b.data());
  }
  state.counters["joints"] = l.motion.num_joints();
}
void BM_PartSetKinematicTarget(benchmark::State& state) {
  HandLoop& l = Frozen();
  for (auto _ : state) l.world.SetKinematicTarget(0, l.target);
}
void BM_PartKdApply(benchmark::State& state) {
  HandLoop& l = Frozen();
  const auto contacts = l.world.Contacts();
  for (auto _ : state) l.kd.Apply(l.world, 0, l.target, contacts);
  // the loads accumulate without a step; they are cleared by the next World::Step
}

// The same call with the stable-PD joint tracker (a dense joint-space solve per step).
void BM_PartKdApplyStablePd(benchmark::State& state) {
  HandLoop& l = Frozen();
  control::KdParams p = KdSupport();
  p.tracker_kind = control::TrackerKind::kStablePd;
  control::KdController kd(Walk().body, p);
  const auto contacts = l.world.Contacts();
  for (auto _ : state) kd.Apply(l.world, 0, l.target, contacts);
}

// World::Create of N characters (XML, MuJoCo's compiler, mjData), ms per world.
void BM_WorldCreate(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  physics::WorldSpec spec{.timestep = kTimestep};
  for (int i = 0; i < n; ++i) {
    spec.characters.push_back(
        physics::CharacterSpec{.name = fmt::format("actor{}", i), .body = Walk().body});
  }
  for (auto _ : state) {
    auto world = physics::World::Create(spec);
    if (!world) {
      state.SkipWithError(world.error().message().c_str());
      return;
    }
    benchmark::DoNotOptimize(world->num_characters());
  }
  state.counters["characters"] = n;
}

// ---------------------------------------------------------------------------------------------
// Independent worlds on all cores: each thread owns a single-character simulation.

void BM_ParallelPipeline(benchmark::State& state) {
  PipelineRun run(1, KdSupport());
  if (!run.error().empty()) {
    state.SkipWithError(run.error().c_str());
    return;
  }
  for (auto _ : state) run.Step(state);
  state.SetItemsProcessed(state.iterations());
}

// Google Benchmark's CSV reporter needs every run to have the counters of the first: each
// benchmark gets the whole set, 0 where it does not apply.
void FillCounters(benchmark::State& state) {
  for (const char* name :
       {"characters", "contacts", "nv", "mjdata_MB", "height_m", "tracking_err_m", "fallen",
        "contacts_us", "sample_us", "set_target_us", "kd_apply_us", "world_step_us", "joints",
        "feet_down"}) {
    if (state.counters.find(name) == state.counters.end()) state.counters[name] = 0;
  }
}

benchmark::internal::Benchmark* Register(const std::string& name,
                                         std::function<void(benchmark::State&)> run) {
  return benchmark::RegisterBenchmark(name.c_str(), [run](benchmark::State& state) {
    run(state);
    FillCounters(state);
  });
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  mju_user_warning = [](const char*) {};  // as World does; it checks the counters itself
  const auto us = benchmark::kMicrosecond;

  Register("RawMjStep/tandem/walk_replay", BM_RawTandemWalkReplay)->Unit(us);
  Register("RawMjStep/tandem/standing", BM_RawTandemStanding)->Unit(us);
  Register("RawMjStep/cmu_humanoid/standing", BM_RawCmuHumanoid)->Unit(us);
  Register("WorldStep/in_air", [](benchmark::State& s) {
    BM_WorldStepGrip(s, 2.0, false);
  })->Unit(us);
  Register("WorldStep/in_air_gripping", [](benchmark::State& s) {
    BM_WorldStepGrip(s, 2.0, true);
  })->Unit(us);
  Register("WorldStep/standing", [](benchmark::State& s) {
    BM_WorldStepGrip(s, 0.0, false);
  })->Unit(us);
  Register("WorldStep/standing_gripping", [](benchmark::State& s) {
    BM_WorldStepGrip(s, 0.0, true);
  })->Unit(us);
  Register("Pipeline/kd_alpha0.5", [](benchmark::State& s) { BM_Pipeline(s, 1, false); })->Unit(us);
  Register("Pipeline/kd_y1", [](benchmark::State& s) { BM_Pipeline(s, 1, true); })->Unit(us);
  Register("Loop/kd_alpha0.5", BM_LoopBreakdown)->Unit(us);
  Register("Part/World::GetCharacterState", BM_PartGetCharacterState)->Unit(us);
  Register("Part/World::GetJointState", BM_PartGetJointState)->Unit(us);
  Register("Part/World::Contacts", BM_PartContacts)->Unit(us);
  Register("Part/SampleKinematicState", BM_PartSampleKinematicState)->Unit(us);
  Register("Part/SampleMotion+FK+BodyTransforms", BM_PartSampleFkOnce)->Unit(us);
  Register("Part/World::SetKinematicTarget", BM_PartSetKinematicTarget)->Unit(us);
  Register("Part/KdController::Apply", BM_PartKdApply)->Unit(us);
  Register("Part/KdController::Apply/stable_pd", BM_PartKdApplyStablePd)->Unit(us);
  Register("Part/World::Create", BM_WorldCreate)
      ->Arg(1)
      ->Iterations(3)
      ->Unit(benchmark::kMillisecond);
  for (const int n : {1, 2, 4, 8, 16, 32}) {
    Register(fmt::format("Scaling/pipeline/{}", n), [n](benchmark::State& s) {
      BM_Pipeline(s, n, false);
    })->Unit(us);
    Register(fmt::format("Scaling/raw/{}", n), [n](benchmark::State& state) {
      ReplaySteps(state, CachedRecording(n), n);
    })->Unit(us);
  }
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<int> threads{1};
  if (cores >= 2) threads.push_back(2);
  if (cores > 2) threads.push_back(cores);
  for (const int t : threads) {
    Register("Parallel/pipeline", BM_ParallelPipeline)->Threads(t)->UseRealTime()->Unit(us);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
