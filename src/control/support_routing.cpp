#include "tandem/control/support_routing.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tandem::control {
namespace {

// [m] radius of a contact patch for the torque about the normal that friction can hold
// (a foot's, roughly: the twist that a standing foot resists before it spins)
constexpr double kTorsionRadius = 0.03;
// of the friction cone, what a share may use: the supports' own friction is already in use
constexpr double kFrictionUse = 0.7;
// [m] added to a support's distance from the centre of mass when sharing: a foot right under it
// does not take everything
constexpr double kShareRadius = 0.05;

double Cross2(const Vec3& o, const Vec3& a, const Vec3& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

Vec3 ClosestOnSegment(const Vec3& a, const Vec3& b, const Vec3& p) {
  const Eigen::Vector2d ab = (b - a).head<2>(), ap = (p - a).head<2>();
  const double len = ab.squaredNorm();
  const double t = len > 0 ? std::clamp(ap.dot(ab) / len, 0.0, 1.0) : 0.0;
  Vec3 q = p;
  q.head<2>() = a.head<2>() + t * ab;
  return q;
}

}  // namespace

Vec3 ClosestPointInHull(std::span<const Vec3> points, const Vec3& p) {
  if (points.empty()) return p;
  // Andrew's monotone chain on xy
  std::vector<Vec3> v(points.begin(), points.end());
  std::sort(v.begin(), v.end(), [](const Vec3& a, const Vec3& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  std::vector<Vec3> hull;
  for (int pass = 0; pass < 2; ++pass) {
    const std::size_t start = hull.size();
    for (const Vec3& q : v) {
      while (hull.size() >= start + 2 && Cross2(hull[hull.size() - 2], hull.back(), q) <= 1e-12) {
        hull.pop_back();
      }
      hull.push_back(q);
    }
    hull.pop_back();
    std::reverse(v.begin(), v.end());
  }
  if (hull.empty()) hull.push_back(v.front());
  if (hull.size() == 1) {
    Vec3 q = p;
    q.head<2>() = hull[0].head<2>();
    return q;
  }
  // inside a counter-clockwise hull of three or more: on the left of every edge
  bool inside = hull.size() >= 3;
  for (std::size_t i = 0; i < hull.size() && inside; ++i) {
    inside = Cross2(hull[i], hull[(i + 1) % hull.size()], p) >= 0;
  }
  if (inside) return p;
  Vec3 best = p;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Vec3 q = ClosestOnSegment(hull[i], hull[(i + 1) % hull.size()], p);
    const double d = (q - p).head<2>().squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = q;
    }
  }
  return best;
}

SupportRouter::SupportRouter(const anim::BodyModel& model) : n_(model.num_bodies()) {
  std::vector<int> depth(n_, 0);
  for (int b = 0; b < n_; ++b) {
    const int p = model.bodies[b].parent;
    depth[b] = p < 0 ? 0 : depth[p] + 1;
  }
  path_.resize(static_cast<std::size_t>(n_) * n_);
  for (int from = 0; from < n_; ++from) {
    for (int to = 0; to < n_; ++to) {
      auto& path = path_[static_cast<std::size_t>(from) * n_ + to];
      std::vector<std::pair<int, int>> down;  // from the common ancestor to `to`
      int u = from, v = to;
      while (u != v) {
        if (depth[u] >= depth[v]) {
          path.push_back({u, +1});  // `from` is on u's side of u's joint
          u = model.bodies[u].parent;
        } else {
          down.push_back({v, -1});
          v = model.bodies[v].parent;
        }
      }
      path.insert(path.end(), down.rbegin(), down.rend());
    }
  }
}

void SupportRouter::Route(std::span<const Wrench> wrenches, const physics::CharacterState& state,
                          std::span<const Support> supports, double friction, double full_load,
                          RoutedWrenches& out) {
  out.joint_torques_w.assign(n_, Vec3::Zero());
  out.residual_force_w.setZero();
  out.residual_torque_w.setZero();
  const auto& frames = state.bodies.bodies_w;
  const auto along = [&](const std::vector<std::pair<int, int>>& path, const Vec3& at,
                         const Vec3& force, const Vec3& torque, double scale) {
    for (const auto& [child, side] : path) {
      out.joint_torques_w[child] +=
          (side * scale) * ((at - frames[child].translation).cross(force) + torque);
    }
  };

  // every wrench moved to the pelvis through the joints in between: the net wrench about the
  // pelvis's centre of mass is what the character needs from outside
  const Vec3& pelvis = state.com_positions_w[0];
  Vec3 net_force = Vec3::Zero(), net_torque = Vec3::Zero();
  for (int b = 0; b < n_; ++b) {
    const Wrench& w = wrenches[b];
    if (w.force_w.isZero() && w.torque_w.isZero()) continue;
    const Vec3& com = state.com_positions_w[b];
    along(Path(b, 0), com, w.force_w, w.torque_w, 1.0);
    net_force += w.force_w;
    net_torque += w.torque_w + (com - pelvis).cross(w.force_w);
  }

  // shares: grips bear all when there are any; the ground's supports by where the centre of mass
  // is over them, as a plank's weight parts between its trestles (the nearer bears more), and
  // only as far as each is loaded yet (a foot coming down takes its part as it lands). By load
  // alone would feed back: the foot that bears more would be given more and the other lifted.
  bool gripped = false;
  for (const Support& s : supports) gripped = gripped || s.grip;
  weights_.assign(supports.size(), 0.0);
  double total = 0;
  for (std::size_t i = 0; i < supports.size(); ++i) {
    const Support& s = supports[i];
    if (s.grip != gripped) continue;
    if (gripped) {
      weights_[i] = 1.0;
    } else if (!s.points_w.empty()) {
      Vec3 middle = Vec3::Zero();
      for (const Vec3& p : s.points_w) middle += p;
      middle /= static_cast<double>(s.points_w.size());
      const double away = (middle - state.com).head<2>().norm();
      weights_[i] = std::min(1.0, std::max(s.load, 0.0) / full_load) / (away + kShareRadius);
    }
    total += weights_[i];
  }
  Vec3 borne_force = Vec3::Zero(), borne_torque = Vec3::Zero();
  if (total > 0) {
    for (std::size_t i = 0; i < supports.size(); ++i) {
      const Support& s = supports[i];
      const double share = weights_[i] / total;
      if (share <= 0) continue;
      Vec3 force = share * net_force;
      Vec3 torque = share * net_torque;
      if (s.grip) {
        // a grip turns freely about its anchor: the share's line of action goes through it
        if (!s.points_w.empty()) torque = -(pelvis - s.points_w[0]).cross(force);
      } else {
        // the ground pushes, within its friction cone
        const double normal = s.load + force.z();
        if (!(normal > 0) || s.points_w.empty()) continue;
        Eigen::Vector2d tangent = force.head<2>();
        const double most = kFrictionUse * friction * normal;
        if (tangent.norm() > most) tangent *= most / tangent.norm();
        force.head<2>() = tangent;
        // its centre of pressure where it touches: the total reaction (the load it already
        // bears, at the middle of its contacts, and this share) about the support's joint
        const Vec3& joint = frames[s.body].translation;
        Vec3 middle = Vec3::Zero();
        for (const Vec3& p : s.points_w) middle += p;
        middle /= static_cast<double>(s.points_w.size());
        const Vec3 reaction = force + Vec3(0, 0, s.load);
        const Vec3 about_joint =
            (middle - joint).cross(Vec3(0, 0, s.load)) + torque + (pelvis - joint).cross(force);
        const double h = joint.z() - middle.z();  // the joint above the contact surface
        Vec3 pressure(joint.x() - (about_joint.y() + h * reaction.x()) / reaction.z(),
                      joint.y() + (about_joint.x() - h * reaction.y()) / reaction.z(), middle.z());
        pressure = ClosestPointInHull(s.points_w, pressure);
        Vec3 held = (pressure - joint).cross(reaction);
        // about the normal: what friction over a small patch holds
        const double twist = kFrictionUse * friction * normal * kTorsionRadius;
        held.z() = held.z() + std::clamp(about_joint.z() - held.z(), -twist, twist);
        torque = held - (middle - joint).cross(Vec3(0, 0, s.load)) - (pelvis - joint).cross(force);
      }
      along(Path(0, s.body), pelvis, force, torque, 1.0);
      borne_force += force;
      borne_torque += torque;
    }
  }
  out.residual_force_w = net_force - borne_force;
  out.residual_torque_w = net_torque - borne_torque;
}

}  // namespace tandem::control
