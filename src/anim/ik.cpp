#include "tandem/anim/ik.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "tandem/anim/kinematics.h"
#include "tandem/core/assert.h"

namespace tandem::anim {

bool IkOptions::Validate() const {
  return chain_length >= 1 && max_iterations >= 1 && tolerance > 0 && damping > 0 && pull >= 0 &&
         pull <= 1 && max_deviation > 0 && max_deviation <= kPi && max_pull_step > 0;
}

IkResult SolveIk(const Skeleton& skeleton, const Pose& q_hat, std::span<const IkTarget> targets,
                 const IkOptions& options, const Pose* initial) {
  TANDEM_ASSERT(options.Validate(), "invalid IkOptions");
  const int n = skeleton.num_joints();
  TANDEM_ASSERT(q_hat.num_joints() == n, "q_hat is a pose of the skeleton");
  TANDEM_ASSERT(options.limits.empty() || static_cast<int>(options.limits.size()) == n,
                "limits are empty or one per joint");
  TANDEM_ASSERT(!initial || initial->num_joints() == n, "the initial pose is of the skeleton");
  IkResult result{initial ? *initial : q_hat, 0.0, 0};
  if (targets.empty()) return result;

  // the joints that may turn: chain_length ancestors of each target's joint (not the joint
  // itself, whose rotation does not move its own origin)
  std::vector<int> column(n, -1);
  std::vector<int> moving;
  for (const IkTarget& t : targets) {
    TANDEM_ASSERT(t.joint >= 0 && t.joint < n, "target joint in range");
    TANDEM_ASSERT(t.chain_length >= 0, "chain_length >= 0");
    const int chain = t.chain_length > 0 ? t.chain_length : options.chain_length;
    int a = skeleton.parents[t.joint];
    for (int k = 0; k < chain && a >= 0; ++k, a = skeleton.parents[a]) {
      if (column[a] < 0) {
        column[a] = static_cast<int>(moving.size());
        moving.push_back(a);
      }
    }
  }
  const int m = static_cast<int>(moving.size());
  const int rows = 3 * static_cast<int>(targets.size());
  Eigen::MatrixXd jacobian(rows, 3 * m);
  Eigen::VectorXd error(rows);
  Eigen::VectorXd deviation(3 * m);
  std::vector<Transform> world(n);
  Pose& pose = result.pose;

  const auto measure = [&]() {
    ForwardKinematics(skeleton, pose.translations, pose.rotations, world);
    double worst = 0;
    for (std::size_t t = 0; t < targets.size(); ++t) {
      const Vec3 e = targets[t].position_w - world[targets[t].joint].translation;
      error.segment<3>(3 * t) = e;
      worst = std::max(worst, e.norm());
    }
    return worst;
  };
  result.max_error = measure();
  while (result.max_error > options.tolerance && result.iterations < options.max_iterations) {
    ++result.iterations;
    // J: a world rotation dtheta at joint j moves a point p below it by dtheta x (p - p_j)
    jacobian.setZero();
    for (std::size_t t = 0; t < targets.size(); ++t) {
      const Vec3 p = world[targets[t].joint].translation;
      for (int a = skeleton.parents[targets[t].joint]; a >= 0; a = skeleton.parents[a]) {
        if (column[a] < 0) continue;
        const Vec3 r = p - world[a].translation;
        Mat3 skew;
        skew << 0, r.z(), -r.y(), -r.z(), 0, r.x(), r.y(), -r.x(), 0;  // -[r]x
        jacobian.block<3, 3>(3 * t, 3 * column[a]) = skew;
      }
    }
    // a hinge turns about its axis only: its columns see just that component of a turn, so the
    // least-squares step leaves the others at zero
    const auto hinge_axis_w = [&](int j) -> std::optional<Vec3> {
      if (options.limits.empty() || !options.limits[j].hinge) return std::nullopt;
      return world[j].rotation * options.limits[j].hinge_axis;
    };
    for (int c = 0; c < m; ++c) {
      if (const auto u = hinge_axis_w(moving[c])) {
        const Mat3 along = *u * u->transpose();
        for (std::size_t t = 0; t < targets.size(); ++t) {
          jacobian.block<3, 3>(3 * t, 3 * c) = jacobian.block<3, 3>(3 * t, 3 * c) * along;
        }
      }
    }
    // d: each moving joint's own (local) turn away from q^, as the world-frame rotation vector
    // that would undo it (local = R_parent^-1 exp(d) R_parent local^)
    for (int c = 0; c < m; ++c) {
      const int j = moving[c];
      const int p = skeleton.parents[j];
      const Quat parent_w = p >= 0 ? world[p].rotation : Quat::Identity();
      deviation.segment<3>(3 * c) =
          parent_w * QuatToRotationVector(pose.rotations[j] * q_hat.rotations[j].conjugate());
    }
    // DLS step for the targets, plus a step back toward q^ inside J's null space (to first
    // order it does not move the targets): dtheta = J+ e - pull (I - J+ J) d
    const double lambda2 = options.damping * options.damping;
    Eigen::MatrixXd gram = jacobian * jacobian.transpose();
    gram.diagonal().array() += lambda2;
    const auto solver = gram.ldlt();
    const Eigen::VectorXd task = jacobian.transpose() * solver.solve(error);
    // the projector onto J's null space uses (almost) no damping: damped, it leaks part of the
    // pull into the targets' directions and leaves a steady error; undamped it stays a
    // projection (eigenvalues sigma^2 / (sigma^2 + eps) in [0, 1]) even near singular poses
    Eigen::MatrixXd gram_null = jacobian * jacobian.transpose();
    gram_null.diagonal().array() += 1e-6 * lambda2;
    const Eigen::VectorXd back =
        deviation - jacobian.transpose() * gram_null.ldlt().solve(jacobian * deviation);
    Eigen::VectorXd pull_step = options.pull * back;
    // large deviations: the projection is first order, so a big pull step leaves the targets
    for (int c = 0; c < m; ++c) {
      if (const auto u = hinge_axis_w(moving[c])) {
        pull_step.segment<3>(3 * c) = *u * u->dot(pull_step.segment<3>(3 * c));
      }
      const double norm = pull_step.segment<3>(3 * c).norm();
      if (norm > options.max_pull_step) pull_step.segment<3>(3 * c) *= options.max_pull_step / norm;
    }
    const Eigen::VectorXd step = task - pull_step;
    // apply: a world-frame turn at joint j is a local turn conjugated by the parent's rotation
    for (int c = 0; c < m; ++c) {
      const int j = moving[c];
      const int p = skeleton.parents[j];
      const Quat parent_w = p >= 0 ? world[p].rotation : Quat::Identity();
      const Quat turn_w = RotationVectorToQuat(step.segment<3>(3 * c));
      Quat local = (parent_w.conjugate() * turn_w * parent_w * pose.rotations[j]).normalized();
      // joint limit: no further than max_deviation from q^'s local rotation
      const double angle = QuatAngularDistance(local, q_hat.rotations[j]);
      if (angle > options.max_deviation) {
        local = q_hat.rotations[j].slerp(options.max_deviation / angle, local).normalized();
      }
      if (!options.limits.empty()) {
        const IkJointLimit& limit = options.limits[j];
        if (limit.hinge) {
          // the twist about the axis (swing-twist decomposition), clamped to the hinge's range
          const Quat relative = limit.reference_l.conjugate() * local;
          double angle = 2.0 * std::atan2(relative.vec().dot(limit.hinge_axis), relative.w());
          if (angle > kPi) angle -= 2 * kPi;
          if (angle < -kPi) angle += 2 * kPi;
          angle = std::clamp(angle, limit.hinge_min, limit.hinge_max);
          local =
              (limit.reference_l * Quat(Eigen::AngleAxisd(angle, limit.hinge_axis))).normalized();
        }
        const double from_reference = QuatAngularDistance(local, limit.reference_l);
        if (from_reference > limit.max_angle) {
          local = limit.reference_l.slerp(limit.max_angle / from_reference, local).normalized();
        }
      }
      pose.rotations[j] = local;
    }
    result.max_error = measure();
  }
  return result;
}

TwoBoneTurns SolveTwoBone(const Vec3& hip, const Vec3& knee, const Vec3& ankle,
                          const Vec3& knee_axis, const Vec3& goal) {
  TwoBoneTurns out;
  // |u + R(d) v|^2 = c + p cos d + q sin d over turns d of the lower bone v about the axis
  const Vec3 u = knee - hip, v = ankle - knee;
  const Vec3 v_par = knee_axis * knee_axis.dot(v);
  const Vec3 v_perp = v - v_par;
  const double c = u.squaredNorm() + v.squaredNorm() + 2 * u.dot(v_par);
  const double p = 2 * u.dot(v_perp), q = 2 * u.dot(knee_axis.cross(v_perp));
  const double r = std::hypot(p, q);
  Vec3 reached = ankle;
  if (r > 1e-12) {
    const double phi = std::atan2(q, p);
    const double a = std::acos(std::clamp(((goal - hip).squaredNorm() - c) / r, -1.0, 1.0));
    const auto wrap = [](double x) { return std::remainder(x, 2 * kPi); };
    const double d1 = wrap(phi + a), d2 = wrap(phi - a);
    out.knee = Quat(Eigen::AngleAxisd(std::abs(d1) < std::abs(d2) ? d1 : d2, knee_axis));
    reached = knee + out.knee * v;
  }
  out.hip = Quat::FromTwoVectors(reached - hip, goal - hip);
  return out;
}

}  // namespace tandem::anim
