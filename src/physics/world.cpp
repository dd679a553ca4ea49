#include "tandem/physics/world.h"

#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <unordered_set>

#include "mjcf.h"
#include "tandem/core/assert.h"

namespace tandem::physics {
namespace {

constexpr double kMaxLinearSpeed = 100.0;   // [m/s] faster than this is a blow-up
constexpr double kMaxAngularSpeed = 200.0;  // [rad/s]

// MuJoCo reports internal errors through a global hook that exits the process by default; we
// turn them into exceptions caught around each call, and keep its warnings off the terminal and
// out of MUJOCO_LOG.TXT (the world checks the warning counters itself).
struct MujocoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
void ThrowMujocoError(const char* message) { throw MujocoError(message); }
void IgnoreMujocoWarning(const char*) {}
void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ThrowMujocoError;
    mju_user_warning = IgnoreMujocoWarning;
  });
}

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
struct VfsDeleter {
  void operator()(mjVFS* v) const {
    mj_deleteVFS(v);
    delete v;
  }
};

Quat ToQuat(const mjtNum* q) { return Quat(q[0], q[1], q[2], q[3]); }
void FromQuat(const Quat& q_in, mjtNum* q) {
  const Quat n = q_in.normalized();
  q[0] = n.w();
  q[1] = n.x();
  q[2] = n.y();
  q[3] = n.z();
}
Vec3 ToVec(const mjtNum* v) { return Vec3(v[0], v[1], v[2]); }

struct CharacterIds {
  std::vector<int> body;  // (nbodies) MuJoCo body id
  std::vector<int> qpos;  // (nbodies) qpos address of the body's joint
  std::vector<int> dof;   // (nbodies) dof address of the body's joint
  bool kinematic = false;
  std::optional<KinematicState> target;
  // loads of the next step, world frame, at each body's centre of mass (nbodies)
  std::vector<Vec3> force_w, torque_w;
  bool loaded = false;
  // a kinematic character's joint velocities as the last step integrated them, before it was
  // put back on its target (World::GetStruckJointState)
  std::vector<double> struck_qvel;
};

struct ObjectIds {
  int body = -1;  // dynamic objects
  int geom = -1;
  int qpos = -1;
  int dof = -1;
  std::size_t next_launch = 0;
};

// qpos and qvel sizes of a body's joint to its parent.
int PositionSize(anim::BodyJointKind kind) {
  return kind == anim::BodyJointKind::kFree ? 7 : kind == anim::BodyJointKind::kBall ? 4 : 1;
}
int VelocitySize(anim::BodyJointKind kind) {
  return kind == anim::BodyJointKind::kFree ? 6 : kind == anim::BodyJointKind::kBall ? 3 : 1;
}

// Names become MuJoCo names inside XML attributes: no '/', quotes, markup or spaces.
bool ValidName(const std::string& name) {
  return !name.empty() && name.find_first_of("/\"<>& ") == std::string::npos;
}

Status ValidateSpec(const WorldSpec& spec) {
  const auto bad = [](std::string where, std::string why) {
    return Error{"invalid world", std::move(where), std::move(why)};
  };
  if (!(spec.timestep > 0 && spec.timestep <= 0.05)) {
    return bad("timestep", fmt::format("must be in (0, 0.05] s, got {}", spec.timestep));
  }
  if (!spec.gravity.allFinite()) return bad("gravity", "must be finite");
  std::unordered_set<std::string> names;
  for (std::size_t i = 0; i < spec.characters.size(); ++i) {
    const CharacterSpec& c = spec.characters[i];
    const std::string where = fmt::format("characters[{}]", i);
    if (!ValidName(c.name)) {
      return bad(where,
                 fmt::format("name '{}' must be non-empty without '/', quotes or spaces", c.name));
    }
    if (!names.insert(c.name).second) return bad(where, fmt::format("duplicate name '{}'", c.name));
    if (c.body.bodies.empty()) return bad(where, "the body model has no bodies");
    if (!(c.joint_damping >= 0) || !(c.joint_armature >= 0) || !(c.friction > 0)) {
      return bad(where, "damping and armature must be >= 0 and friction > 0");
    }
  }
  names.clear();
  for (std::size_t i = 0; i < spec.objects.size(); ++i) {
    const ObjectSpec& o = spec.objects[i];
    const std::string where = fmt::format("objects[{}]", i);
    if (!ValidName(o.name)) {
      return bad(where,
                 fmt::format("name '{}' must be non-empty without '/', quotes or spaces", o.name));
    }
    if (!names.insert(o.name).second) return bad(where, fmt::format("duplicate name '{}'", o.name));
    const int dims = o.shape == Shape::kSphere ? 1 : o.shape == Shape::kCapsule ? 2 : 3;
    for (int k = 0; k < dims; ++k) {
      if (!(o.size[k] > 0) || !std::isfinite(o.size[k])) {
        return bad(where, "sizes must be positive and finite");
      }
    }
    if (o.dynamic && !(o.mass > 0 && std::isfinite(o.mass))) {
      return bad(where, fmt::format("mass must be positive, got {}", o.mass));
    }
    if (!o.pose.translation.allFinite() || !o.velocity.allFinite() || !(o.friction > 0)) {
      return bad(where, "pose and velocity must be finite and friction positive");
    }
    for (const Launch& l : o.launches) {
      if (!l.position.allFinite() || !l.velocity.allFinite() || !(l.time >= 0)) {
        return bad(where, "launches need a time >= 0 and finite position and velocity");
      }
      if (!o.dynamic) return bad(where, "a static object cannot be launched");
    }
  }
  for (std::size_t i = 0; i < spec.grips.size(); ++i) {
    const GripSpec& g = spec.grips[i];
    const std::string where = fmt::format("grips[{}]", i);
    if (g.character < 0 || g.character >= static_cast<int>(spec.characters.size())) {
      return bad(where, fmt::format("character {} is not in the world", g.character));
    }
    const int nbodies = spec.characters[g.character].body.num_bodies();
    if (g.body < 0 || g.body >= nbodies) {
      return bad(where, fmt::format("body {} is not one of the character's {}", g.body, nbodies));
    }
    if (!g.anchor_l.allFinite() || !g.target_w.allFinite()) {
      return bad(where, "anchor and target must be finite");
    }
    if (!(g.time_constant >= 2 * spec.timestep) || !std::isfinite(g.time_constant)) {
      return bad(where, fmt::format("time constant must be at least two timesteps ({} s), got {}",
                                    2 * spec.timestep, g.time_constant));
    }
  }
  return {};
}

}  // namespace

struct World::Impl {
  WorldSpec spec;
  std::string xml;
  std::unique_ptr<mjModel, ModelDeleter> model;
  std::unique_ptr<mjData, DataDeleter> data;
  std::vector<CharacterIds> characters;
  std::vector<ObjectIds> objects;
  std::vector<int> grips;  // MuJoCo equality id of each grip
  // MuJoCo body id -> (character, body index); -1 for objects and the world
  std::vector<std::pair<int, int>> body_owner;
  std::vector<int> geom_object;  // MuJoCo geom id -> object index or -1
  std::vector<WorldEvent> events;
  std::vector<Contact> contacts;  // solved in the last step, forces included
  std::vector<Vec3> grip_forces;  // [N] on each grip's body in the last step, world
  int bad_qacc_warnings = 0;
  // qpos or qvel was written since the last mj_step1: positions, velocities and contacts in
  // mjData are out of date and the next step recomputes them first
  bool stale = false;

  mjModel* m() const { return model.get(); }
  mjData* d() const { return data.get(); }

  void WriteState(int c, const KinematicState& s) {
    const CharacterIds& ids = characters[c];
    const anim::BodyModel& bm = spec.characters[c].body;
    mjtNum* qpos = d()->qpos;
    mjtNum* qvel = d()->qvel;
    for (int b = 0; b < bm.num_bodies(); ++b) {
      const anim::Body& body = bm.bodies[b];
      const Transform& pose = s.bodies_w[b];
      const int qa = ids.qpos[b];
      const int da = ids.dof[b];
      if (body.parent < 0) {
        for (int k = 0; k < 3; ++k) qpos[qa + k] = pose.translation[k];
        FromQuat(pose.rotation, qpos + qa + 3);
        const Vec3 w_local = pose.rotation.conjugate() * s.angular_velocities_w[b];
        for (int k = 0; k < 3; ++k) {
          qvel[da + k] = s.linear_velocities_w[b][k];
          qvel[da + 3 + k] = w_local[k];
        }
        continue;
      }
      const Transform& parent = s.bodies_w[body.parent];
      // joint coordinates are measured from the body's reference rotation in its parent
      const Quat relative =
          body.rotation_in_parent.conjugate() * parent.rotation.conjugate() * pose.rotation;
      const Vec3 w_rel = pose.rotation.conjugate() *
                         (s.angular_velocities_w[b] - s.angular_velocities_w[body.parent]);
      if (body.kind == anim::BodyJointKind::kHinge) {
        // the twist about the hinge axis; the rest of the rotation cannot be expressed
        const Vec3& a = body.hinge_axis;
        double angle = 2.0 * std::atan2(relative.vec().dot(a), relative.w());
        if (angle > kPi) angle -= 2 * kPi;
        if (angle < -kPi) angle += 2 * kPi;
        qpos[qa] = angle;
        qvel[da] = w_rel.dot(a);
      } else {
        FromQuat(relative, qpos + qa);
        for (int k = 0; k < 3; ++k) qvel[da + k] = w_rel[k];
      }
    }
  }

  bool CharacterDiverged(int c, std::string& why) const {
    const CharacterIds& ids = characters[c];
    const anim::BodyModel& bm = spec.characters[c].body;
    for (int b = 0; b < bm.num_bodies(); ++b) {
      const int nq = PositionSize(bm.bodies[b].kind);
      const int nv = VelocitySize(bm.bodies[b].kind);
      for (int k = 0; k < nq; ++k) {
        if (!std::isfinite(d()->qpos[ids.qpos[b] + k])) {
          why = fmt::format("non-finite position of {}", bm.bodies[b].name);
          return true;
        }
      }
      for (int k = 0; k < nv; ++k) {
        const double v = d()->qvel[ids.dof[b] + k];
        const double limit = (nq == 7 && k < 3) ? kMaxLinearSpeed : kMaxAngularSpeed;
        if (!std::isfinite(v) || std::abs(v) > limit) {
          why = fmt::format("{} speed {} of {} over the limit {}",
                            nq == 7 && k < 3 ? "linear" : "angular", v, bm.bodies[b].name, limit);
          return true;
        }
      }
    }
    return false;
  }

  void ResetCharacter(int c) {
    CharacterIds& ids = characters[c];
    ids.kinematic = true;
    if (ids.target) {
      WriteState(c, *ids.target);
      return;
    }
    const anim::BodyModel& bm = spec.characters[c].body;
    for (int b = 0; b < bm.num_bodies(); ++b) {
      const int nq = PositionSize(bm.bodies[b].kind);
      const int nv = VelocitySize(bm.bodies[b].kind);
      for (int k = 0; k < nq; ++k) d()->qpos[ids.qpos[b] + k] = m()->qpos0[ids.qpos[b] + k];
      for (int k = 0; k < nv; ++k) d()->qvel[ids.dof[b] + k] = 0;
    }
  }

  // Joint-space loads of the body wrenches: for each dof j, cdof_j . W, where W is the wrench of
  // the dof's body's subtree about the tree's centre of mass (MuJoCo's com-based frame). One
  // pass from the leaves up, O(bodies + dofs), instead of a Jacobian per loaded body (what
  // xfrc_applied costs inside mj_step: O(bodies x dofs)).
  void WriteBodyLoads() {
    const mjModel* m = this->m();
    mjData* d = this->d();
    for (std::size_t c = 0; c < characters.size(); ++c) {
      CharacterIds& ids = characters[c];
      if (!ids.loaded) continue;
      const anim::BodyModel& bm = spec.characters[c].body;
      const int n = bm.num_bodies();
      const Vec3 c0 = ToVec(d->subtree_com + 3 * m->body_rootid[ids.body[0]]);
      for (int b = 0; b < n; ++b) {
        ids.torque_w[b] += (ToVec(d->xipos + 3 * ids.body[b]) - c0).cross(ids.force_w[b]);
      }
      for (int b = n - 1; b > 0; --b) {
        const int p = bm.bodies[b].parent;
        ids.force_w[p] += ids.force_w[b];
        ids.torque_w[p] += ids.torque_w[b];
      }
      for (int b = 0; b < n; ++b) {
        const int nv = VelocitySize(bm.bodies[b].kind);
        for (int k = 0; k < nv; ++k) {
          const int j = ids.dof[b] + k;
          const mjtNum* cdof = d->cdof + 6 * j;
          d->qfrc_applied[j] +=
              ToVec(cdof).dot(ids.torque_w[b]) + ToVec(cdof + 3).dot(ids.force_w[b]);
        }
      }
      std::fill(ids.force_w.begin(), ids.force_w.end(), Vec3::Zero());
      std::fill(ids.torque_w.begin(), ids.torque_w.end(), Vec3::Zero());
      ids.loaded = false;
    }
  }

  void CacheContacts() {
    const mjModel* m = this->m();
    const mjData* d = this->d();
    contacts.clear();
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& con = d->contact[i];
      Contact c;
      c.a = SideOfGeom(con.geom1);
      c.b = SideOfGeom(con.geom2);
      c.position_w = ToVec(con.pos);
      c.normal_w = ToVec(con.frame);
      mjtNum f[6];
      mj_contactForce(m, d, i, f);
      // the contact frame's rows are the normal and two tangents; f is in that frame
      Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> frame(con.frame);
      c.force_w = frame.transpose() * Vec3(f[0], f[1], f[2]);
      contacts.push_back(c);
    }
    // a connect equality's three rows are the world-frame components of body1's anchor minus
    // the world point, so their forces are the force on body1 there
    grip_forces.assign(grips.size(), Vec3::Zero());
    for (int r = 0; r < d->nefc; ++r) {
      if (d->efc_type[r] != mjCNSTR_EQUALITY) continue;
      const auto g = std::find(grips.begin(), grips.end(), d->efc_id[r]);
      if (g == grips.end()) continue;
      // rows of one equality are consecutive: x, y, z
      int k = 0;
      while (k < 3 && r - k - 1 >= 0 && d->efc_type[r - k - 1] == mjCNSTR_EQUALITY &&
             d->efc_id[r - k - 1] == d->efc_id[r]) {
        ++k;
      }
      grip_forces[g - grips.begin()][k] = d->efc_force[r];
    }
  }

  // mj_forward after a state write: positions, velocities, contacts and their forces.
  void Forward() {
    try {
      mj_forward(m(), d());
    } catch (const MujocoError&) {
      mj_resetData(m(), d());
      mj_forward(m(), d());
    }
    CacheContacts();
    stale = false;
  }

  ContactSide SideOfGeom(int geom) const {
    ContactSide side;
    if (geom_object[geom] >= 0) {
      side.kind = ContactSide::Kind::kObject;
      side.index = geom_object[geom];
      return side;
    }
    const auto [c, b] = body_owner[m()->geom_bodyid[geom]];
    if (c >= 0) {
      side.kind = ContactSide::Kind::kCharacter;
      side.index = c;
      side.body = b;
    }
    return side;
  }
};

World::World(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;
World::~World() = default;

Result<World> World::Create(const WorldSpec& spec) {
  if (auto st = ValidateSpec(spec); !st) return st.error();
  InstallMujocoHandlers();
  auto impl = std::make_unique<Impl>();
  impl->spec = spec;
  impl->xml = WorldXml(spec);

  // load from memory through MuJoCo's virtual file system
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  const char* kFile = "tandem_world.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), kFile, static_cast<int>(impl->xml.size())) != 0) {
    return Error{"cannot build the world", "model", "MuJoCo's virtual file system is full"};
  }
  const int index = mj_findFileVFS(vfs.get(), kFile);
  std::copy(impl->xml.begin(), impl->xml.end(), static_cast<char*>(vfs->filedata[index]));
  char error[1024] = "";
  try {
    impl->model.reset(mj_loadXML(kFile, vfs.get(), error, sizeof(error)));
  } catch (const MujocoError& e) {
    return Error{"cannot build the world", "model", e.what()};
  }
  if (!impl->model) return Error{"cannot build the world", "model", error};
  impl->data.reset(mj_makeData(impl->m()));
  if (!impl->data) return Error{"cannot build the world", "model", "out of memory"};

  mjModel* m = impl->m();
  impl->body_owner.assign(m->nbody, {-1, -1});
  impl->geom_object.assign(m->ngeom, -1);
  for (std::size_t c = 0; c < spec.characters.size(); ++c) {
    const CharacterSpec& cs = spec.characters[c];
    CharacterIds ids;
    for (const anim::Body& body : cs.body.bodies) {
      const std::string name = cs.name + "/" + body.name;
      const int id = mj_name2id(m, mjOBJ_BODY, name.c_str());
      const int joint = mj_name2id(m, mjOBJ_JOINT, name.c_str());
      if (id < 0 || joint < 0) return Error{"cannot build the world", name, "missing in the model"};
      ids.body.push_back(id);
      ids.qpos.push_back(m->jnt_qposadr[joint]);
      ids.dof.push_back(m->jnt_dofadr[joint]);
      impl->body_owner[id] = {static_cast<int>(c), static_cast<int>(ids.body.size()) - 1};
    }
    ids.force_w.assign(ids.body.size(), Vec3::Zero());
    ids.torque_w.assign(ids.body.size(), Vec3::Zero());
    impl->characters.push_back(std::move(ids));
  }
  for (std::size_t o = 0; o < spec.objects.size(); ++o) {
    const std::string name = "object/" + spec.objects[o].name;
    ObjectIds ids;
    ids.geom = mj_name2id(m, mjOBJ_GEOM, name.c_str());
    if (spec.objects[o].dynamic) {
      ids.body = mj_name2id(m, mjOBJ_BODY, name.c_str());
      const int joint = mj_name2id(m, mjOBJ_JOINT, name.c_str());
      ids.qpos = m->jnt_qposadr[joint];
      ids.dof = m->jnt_dofadr[joint];
    }
    impl->geom_object[ids.geom] = static_cast<int>(o);
    impl->objects.push_back(ids);
  }
  // grips: the compiler put the world-side anchor where the body's anchor is in the model's
  // reference pose; the target replaces it (for a connect to the world, eq_data[3..5] is the
  // anchor in world coordinates)
  for (std::size_t g = 0; g < spec.grips.size(); ++g) {
    const int id = mj_name2id(m, mjOBJ_EQUALITY, fmt::format("grip/{}", g).c_str());
    if (id < 0)
      return Error{"cannot build the world", fmt::format("grips[{}]", g), "missing in the model"};
    impl->grips.push_back(id);
    for (int k = 0; k < 3; ++k) m->eq_data[id * mjNEQDATA + 3 + k] = spec.grips[g].target_w[k];
    m->eq_active[id] = spec.grips[g].active ? 1 : 0;
  }
  // initial object velocities
  for (std::size_t o = 0; o < spec.objects.size(); ++o) {
    if (!spec.objects[o].dynamic) continue;
    for (int k = 0; k < 3; ++k)
      impl->d()->qvel[impl->objects[o].dof + k] = spec.objects[o].velocity[k];
  }
  try {
    mj_forward(m, impl->d());
  } catch (const MujocoError& e) {
    return Error{"cannot build the world", "model", e.what()};
  }
  impl->CacheContacts();
  return World(std::move(impl));
}

const WorldSpec& World::spec() const { return impl_->spec; }
double World::time() const { return impl_->d()->time; }
int World::num_characters() const { return static_cast<int>(impl_->characters.size()); }
int World::num_bodies(int c) const { return impl_->spec.characters[c].body.num_bodies(); }
const std::string& World::ModelXml() const { return impl_->xml; }

void World::SetCharacterState(int c, const KinematicState& state) {
  TANDEM_ASSERT(static_cast<int>(state.bodies_w.size()) == num_bodies(c) &&
                    state.linear_velocities_w.size() == state.bodies_w.size() &&
                    state.angular_velocities_w.size() == state.bodies_w.size(),
                "kinematic state does not match the character");
  impl_->WriteState(c, state);
  try {
    mj_forward(impl_->m(), impl_->d());
  } catch (const MujocoError&) {
    impl_->ResetCharacter(c);
    impl_->Forward();
    return;
  }
  impl_->CacheContacts();
  impl_->stale = false;
}

CharacterState World::GetCharacterState(int c) const {
  CharacterState s;
  GetCharacterState(c, s);
  return s;
}

void World::GetCharacterState(int c, CharacterState& s) const {
  const mjModel* m = impl_->m();
  const mjData* d = impl_->d();
  const CharacterIds& ids = impl_->characters[c];
  const int n = num_bodies(c);
  s.bodies.bodies_w.resize(n);
  s.bodies.linear_velocities_w.resize(n);
  s.bodies.angular_velocities_w.resize(n);
  s.com_positions_w.resize(n);
  s.com = s.linear_momentum = s.angular_momentum = Vec3::Zero();
  s.kinetic_energy = 0;
  // cvel is [angular; linear at the tree's centre of mass c0]: a point p moves at v + w x (p - c0)
  const Vec3 c0 = ToVec(d->subtree_com + 3 * m->body_rootid[ids.body[0]]);
  double mass = 0;
  for (int b = 0; b < n; ++b) {
    const int id = ids.body[b];
    const Vec3 origin = ToVec(d->xpos + 3 * id);
    const Vec3 w = ToVec(d->cvel + 6 * id);
    const Vec3 v0 = ToVec(d->cvel + 6 * id + 3);
    s.bodies.bodies_w[b] = Transform{ToQuat(d->xquat + 4 * id), origin};
    s.bodies.angular_velocities_w[b] = w;
    s.bodies.linear_velocities_w[b] = v0 + w.cross(origin - c0);
    s.com_positions_w[b] = ToVec(d->xipos + 3 * id);
    const double mb = m->body_mass[id];
    mass += mb;
    s.com += mb * s.com_positions_w[b];
    s.linear_momentum += mb * (v0 + w.cross(s.com_positions_w[b] - c0));
  }
  if (mass > 0) s.com /= mass;
  for (int b = 0; b < n; ++b) {
    const int id = ids.body[b];
    const double mb = m->body_mass[id];
    const Vec3& w = s.bodies.angular_velocities_w[b];
    const Vec3 com_velocity = ToVec(d->cvel + 6 * id + 3) + w.cross(s.com_positions_w[b] - c0);
    Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> r(d->ximat + 9 * id);
    const Vec3 inertia_diag = ToVec(m->body_inertia + 3 * id);
    const Vec3 spin = r * inertia_diag.asDiagonal() * (r.transpose() * w);
    s.angular_momentum += (s.com_positions_w[b] - s.com).cross(mb * com_velocity) + spin;
    s.kinetic_energy += 0.5 * mb * com_velocity.squaredNorm() + 0.5 * w.dot(spin);
  }
}

double World::KineticEnergy(int c, const KinematicState& state) const {
  const mjModel* m = impl_->m();
  const CharacterIds& ids = impl_->characters[c];
  double energy = 0;
  for (int b = 0; b < num_bodies(c); ++b) {
    const int id = ids.body[b];
    const Quat& frame = state.bodies_w[b].rotation;
    const Vec3& w = state.angular_velocities_w[b];
    const Vec3 v = state.linear_velocities_w[b] + w.cross(frame * ToVec(m->body_ipos + 3 * id));
    const Quat inertial = frame * ToQuat(m->body_iquat + 4 * id);
    const Vec3 w_i = inertial.conjugate() * w;
    energy += 0.5 * m->body_mass[id] * v.squaredNorm() +
              0.5 * w_i.dot(ToVec(m->body_inertia + 3 * id).cwiseProduct(w_i));
  }
  return energy;
}

JointState World::GetJointState(int c) const {
  JointState js;
  GetJointState(c, js);
  return js;
}

void World::GetJointState(int c, JointState& js) const {
  const mjData* d = impl_->d();
  const CharacterIds& ids = impl_->characters[c];
  const anim::BodyModel& bm = impl_->spec.characters[c].body;
  const int n = bm.num_bodies();
  js.rotations.assign(n, Quat::Identity());
  js.velocities.assign(n, Vec3::Zero());
  js.hinge_angles.assign(n, 0.0);
  for (int b = 1; b < n; ++b) {
    const anim::Body& body = bm.bodies[b];
    if (body.kind == anim::BodyJointKind::kHinge) {
      const double angle = d->qpos[ids.qpos[b]];
      js.hinge_angles[b] = angle;
      js.rotations[b] = body.rotation_in_parent * Quat(Eigen::AngleAxisd(angle, body.hinge_axis));
      js.velocities[b] = body.hinge_axis * d->qvel[ids.dof[b]];
    } else if (body.kind == anim::BodyJointKind::kBall) {
      js.rotations[b] = (body.rotation_in_parent * ToQuat(d->qpos + ids.qpos[b])).normalized();
      js.velocities[b] = ToVec(d->qvel + ids.dof[b]);
    }
  }
}

void World::GetStruckJointState(int c, JointState& js) const {
  GetJointState(c, js);
  const CharacterIds& ids = impl_->characters[c];
  const anim::BodyModel& bm = impl_->spec.characters[c].body;
  const bool struck = ids.kinematic && !ids.struck_qvel.empty();
  // the body's velocity dofs
  const auto qvel = [&](int b) {
    return struck ? ids.struck_qvel.data() + (ids.dof[b] - ids.dof[0])
                  : impl_->d()->qvel + ids.dof[b];
  };
  js.velocities[0] = ToVec(qvel(0) + 3);  // the free joint's angular part, local
  for (int b = 1; b < bm.num_bodies(); ++b) {
    const anim::Body& body = bm.bodies[b];
    if (body.kind == anim::BodyJointKind::kHinge) {
      js.velocities[b] = body.hinge_axis * *qvel(b);
    } else if (body.kind == anim::BodyJointKind::kBall) {
      js.velocities[b] = ToVec(qvel(b));
    }
  }
}

void World::GetJointDynamics(int c, Eigen::MatrixXd& mass, Eigen::VectorXd& bias) const {
  const mjModel* m = impl_->m();
  const mjData* d = impl_->d();
  const CharacterIds& ids = impl_->characters[c];
  const anim::BodyModel& bm = impl_->spec.characters[c].body;
  int nv = 0;
  for (const anim::Body& b : bm.bodies) nv += VelocitySize(b.kind);
  const int first = ids.dof[0];  // a character is one tree: its dofs are consecutive
  mass.setZero(nv, nv);
  bias.resize(nv);
  // qM holds, for each dof i, M(i, j) for j = i and then up its chain of parent dofs
  for (int i = 0; i < nv; ++i) {
    int adr = m->dof_Madr[first + i];
    for (int j = first + i; j >= 0; j = m->dof_parentid[j]) {
      TANDEM_ASSERT(j >= first, "a character's dofs form one tree");
      const double v = d->qM[adr++];
      mass(i, j - first) = v;
      mass(j - first, i) = v;
    }
    bias[i] = d->qfrc_bias[first + i] - d->qfrc_passive[first + i];
  }
}

int World::JointDofIndex(int c, int body) const {
  const CharacterIds& ids = impl_->characters[c];
  return ids.dof[body] - ids.dof[0];
}

void World::KeepStruckVelocities(int c) {
  CharacterIds& ids = impl_->characters[c];
  if (!ids.kinematic || ids.struck_qvel.empty()) return;
  std::copy(ids.struck_qvel.begin(), ids.struck_qvel.end(), impl_->d()->qvel + ids.dof[0]);
  impl_->stale = true;  // the velocity stage of the next step's mj_step1 sees them
}

void World::SetKinematic(int c, bool kinematic) {
  CharacterIds& ids = impl_->characters[c];
  if (ids.kinematic != kinematic) ids.struck_qvel.clear();
  ids.kinematic = kinematic;
}
bool World::kinematic(int c) const { return impl_->characters[c].kinematic; }
void World::SetKinematicTarget(int c, const KinematicState& target) {
  TANDEM_ASSERT(static_cast<int>(target.bodies_w.size()) == num_bodies(c),
                "kinematic target does not match the character");
  impl_->characters[c].target = target;
}

void World::ApplyBodyForce(int c, int body, const Vec3& force_w) {
  CharacterIds& ids = impl_->characters[c];
  ids.force_w[body] += force_w;
  ids.loaded = true;
}

void World::ApplyBodyTorque(int c, int body, const Vec3& torque_w) {
  CharacterIds& ids = impl_->characters[c];
  ids.torque_w[body] += torque_w;
  ids.loaded = true;
}

void World::ApplyJointTorque(int c, int body, const Vec3& torque_l) {
  const anim::Body& b = impl_->spec.characters[c].body.bodies[body];
  TANDEM_ASSERT(b.parent >= 0, "the root body has no joint to its parent");
  mjtNum* q = impl_->d()->qfrc_applied + impl_->characters[c].dof[body];
  if (b.kind == anim::BodyJointKind::kHinge) {
    q[0] += torque_l.dot(b.hinge_axis);
  } else {
    for (int k = 0; k < 3; ++k) q[k] += torque_l[k];
  }
}

void World::Step() {
  Impl& w = *impl_;
  mjModel* m = w.m();
  mjData* d = w.d();

  // scripted launches that are due
  for (std::size_t o = 0; o < w.objects.size(); ++o) {
    ObjectIds& ids = w.objects[o];
    const auto& launches = w.spec.objects[o].launches;
    while (ids.next_launch < launches.size() &&
           launches[ids.next_launch].time <= d->time + 0.5 * m->opt.timestep) {
      const Launch& l = launches[ids.next_launch++];
      LaunchObject(static_cast<int>(o), l.position, l.velocity);
    }
  }
  // mj_step split in two: mj_step1 (positions, velocities, collisions) ran at the end of the
  // last step, so the state read between steps is the integrated one; here mj_step2
  // (forces, constraints, integration) after the body loads are in joint space
  bool failed = false;
  std::string failure;
  try {
    if (w.stale) mj_step1(m, d);
    w.WriteBodyLoads();
    mj_step2(m, d);
  } catch (const MujocoError& e) {
    failed = true;
    failure = e.what();
  }
  mju_zero(d->qfrc_applied, m->nv);
  w.CacheContacts();

  // MuJoCo resets the whole state when accelerations go bad; every character was affected
  const int bad = d->warning[mjWARN_BADQACC].number;
  if (bad != w.bad_qacc_warnings) {
    w.bad_qacc_warnings = bad;
    failed = true;
    failure = "bad accelerations: MuJoCo reset the state";
  }
  for (int c = 0; c < num_characters(); ++c) {
    std::string why = failure;
    if (failed || w.CharacterDiverged(c, why)) {
      w.ResetCharacter(c);
      w.events.push_back(
          {WorldEvent::Kind::kDivergence, d->time, c,
           fmt::format("{}: {}; back to kinematic playback", w.spec.characters[c].name, why)});
    }
  }
  // kinematic characters end the step on their target (the target of the step's end time),
  // having moved through the step with the target velocity they were given at the last one
  for (int c = 0; c < num_characters(); ++c) {
    if (w.characters[c].kinematic && w.characters[c].target) {
      CharacterIds& ids = w.characters[c];
      const int first = ids.dof[0];  // a character is one tree: its dofs are consecutive
      int nv = 0;
      for (const anim::Body& b : w.spec.characters[c].body.bodies) nv += VelocitySize(b.kind);
      ids.struck_qvel.assign(d->qvel + first, d->qvel + first + nv);
      w.WriteState(c, *w.characters[c].target);
    }
  }
  try {
    mj_step1(m, d);
    w.stale = false;
  } catch (const MujocoError&) {
    mj_resetData(m, d);
    w.Forward();
  }
}

std::span<const Contact> World::Contacts() const { return impl_->contacts; }

std::vector<WorldEvent> World::TakeEvents() { return std::exchange(impl_->events, {}); }

void World::LaunchObject(int o, const Vec3& position, const Vec3& velocity) {
  const ObjectIds& ids = impl_->objects[o];
  TANDEM_ASSERT(ids.body >= 0, "only dynamic objects can be launched");
  mjData* d = impl_->d();
  for (int k = 0; k < 3; ++k) {
    d->qpos[ids.qpos + k] = position[k];
    d->qvel[ids.dof + k] = velocity[k];
    d->qvel[ids.dof + 3 + k] = 0;
  }
  impl_->stale = true;
  impl_->events.push_back(
      {WorldEvent::Kind::kLaunch, d->time, o,
       fmt::format("{} launched at {:.2f} m/s", impl_->spec.objects[o].name, velocity.norm())});
}

Transform World::ObjectPose(int o) const {
  const ObjectIds& ids = impl_->objects[o];
  const mjData* d = impl_->d();
  if (ids.body < 0) return impl_->spec.objects[o].pose;
  return Transform{ToQuat(d->xquat + 4 * ids.body), ToVec(d->xpos + 3 * ids.body)};
}

Vec3 World::ObjectVelocity(int o) const {
  const ObjectIds& ids = impl_->objects[o];
  if (ids.body < 0) return Vec3::Zero();
  return ToVec(impl_->d()->qvel + ids.dof);
}

void World::SetGrip(int grip, bool active, const Vec3& target_w) {
  TANDEM_ASSERT(grip >= 0 && grip < static_cast<int>(impl_->grips.size()) && target_w.allFinite(),
                "grip in range, target finite");
  impl_->spec.grips[grip].target_w = target_w;
  mjtNum* data = impl_->m()->eq_data + impl_->grips[grip] * mjNEQDATA;
  for (int k = 0; k < 3; ++k) data[3 + k] = target_w[k];
  SetGrip(grip, active);
}

void World::SetGrip(int grip, bool active) {
  TANDEM_ASSERT(grip >= 0 && grip < static_cast<int>(impl_->grips.size()), "grip in range");
  impl_->spec.grips[grip].active = active;
  impl_->m()->eq_active[impl_->grips[grip]] = active ? 1 : 0;
}

bool World::grip_active(int grip) const {
  TANDEM_ASSERT(grip >= 0 && grip < static_cast<int>(impl_->grips.size()), "grip in range");
  return impl_->m()->eq_active[impl_->grips[grip]] != 0;
}

Vec3 World::GripPoint(int grip) const {
  TANDEM_ASSERT(grip >= 0 && grip < static_cast<int>(impl_->grips.size()), "grip in range");
  const GripSpec& g = impl_->spec.grips[grip];
  const int body = impl_->characters[g.character].body[g.body];
  const mjData* d = impl_->d();
  return ToVec(d->xpos + 3 * body) + ToQuat(d->xquat + 4 * body) * g.anchor_l;
}

Vec3 World::GripForce(int grip) const {
  TANDEM_ASSERT(grip >= 0 && grip < static_cast<int>(impl_->grips.size()), "grip in range");
  return impl_->grip_forces.empty() ? Vec3::Zero() : impl_->grip_forces[grip];
}

double World::GripError(int grip) const {
  return (GripPoint(grip) - impl_->spec.grips[grip].target_w).norm();
}

Result<std::string> CharacterModelXml(const CharacterSpec& character) {
  WorldSpec spec;
  spec.characters.push_back(character);
  if (auto st = ValidateSpec(spec); !st) return st.error();
  return WorldXml(spec);
}

}  // namespace tandem::physics
