#include "tandem/anim/floor.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "internal/foot_track.h"
#include "tandem/anim/ik.h"
#include "tandem/anim/kinematics.h"

namespace tandem::anim {

namespace internal {

FootTrack TrackFoot(const Skeleton& skeleton, const Body& foot, std::span<const Transform> joints_w,
                    int num_frames, double frame_rate) {
  const std::size_t nj = skeleton.num_joints();
  FootTrack track;
  track.lowest.resize(num_frames);
  track.speed.resize(num_frames);
  track.fastest.resize(num_frames);
  const auto point = [&](int f, int j, bool end) {
    const Transform& t = joints_w[f * nj + j];
    return end ? t.Apply(*skeleton.end_sites[j]) : t.translation;
  };
  for (int f = 0; f < num_frames; ++f) {
    const int before = std::max(f - 1, 0), after = std::min(f + 1, num_frames - 1);
    const double dt = after > before ? (after - before) / frame_rate : 1.0;
    double lowest = std::numeric_limits<double>::infinity();
    double slowest = after > before ? std::numeric_limits<double>::infinity() : 0.0;
    double fastest = 0;
    for (int j : foot.merged_joints) {
      for (bool end : {false, true}) {
        if (end && !skeleton.end_sites[j]) continue;
        lowest = std::min(lowest, point(f, j, end).z());
        if (after > before) {
          const double v = (point(after, j, end) - point(before, j, end)).norm() / dt;
          slowest = std::min(slowest, v);
          fastest = std::max(fastest, v);
        }
      }
    }
    track.lowest[f] = lowest;
    track.speed[f] = slowest;
    track.fastest[f] = fastest;
  }
  return track;
}

}  // namespace internal

namespace {

constexpr Segment kFeet[2] = {Segment::kFootLeft, Segment::kFootRight};
// [m] a fitted floor that some foot passes further below than this is not one the feet stood on
constexpr double kDeepestBelow = 0.025;

struct Sample {
  double x, y, h;  // [m] where the foot is and its lowest point, capture coordinates
  bool resting;    // slow enough to stand
};

struct Plane {
  double a = 0, b = 0, c = 0;  // h = a + b (x - x0) + c (y - y0)
  double x0 = 0, y0 = 0;
  double At(double x, double y) const { return a + b * (x - x0) + c * (y - y0); }
};

// Least squares over the samples with `use` set, a ridge of `ridge` per sample on the slope;
// `flat`: no slope.
Plane FitPlane(std::span<const Sample> samples, std::span<const std::uint8_t> use, double ridge,
               bool flat = false) {
  Plane p;
  double n = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!use[i]) continue;
    p.x0 += samples[i].x;
    p.y0 += samples[i].y;
    n += 1;
  }
  if (n == 0) return p;
  p.x0 /= n;
  p.y0 /= n;
  // normal equations of (a, b, c); the centred coordinates decouple a from the slope
  Eigen::Matrix2d m = Eigen::Matrix2d::Identity() * ridge * n;
  Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
  double sum_h = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!use[i]) continue;
    const Eigen::Vector2d d(samples[i].x - p.x0, samples[i].y - p.y0);
    m += d * d.transpose();
    rhs += d * samples[i].h;
    sum_h += samples[i].h;
  }
  p.a = sum_h / n;
  if (flat) return p;
  const Eigen::Vector2d slope = m.ldlt().solve(rhs);
  p.b = slope.x();
  p.c = slope.y();
  return p;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

Floor FitFloor(const BodyModel& model, const Motion& motion, const FloorOptions& options) {
  Floor floor;
  const int n = motion.num_frames;
  if (n == 0) return floor;
  const std::vector<Transform> world = ForwardKinematicsClip(motion);
  const std::size_t nj = motion.num_joints();
  std::vector<Sample> samples;
  samples.reserve(2 * static_cast<std::size_t>(n));
  std::vector<double> lowest_per_frame(n, std::numeric_limits<double>::infinity());
  for (Segment s : kFeet) {
    const Body& foot = model.body(s);
    const internal::FootTrack track =
        internal::TrackFoot(motion.skeleton, foot, world, n, motion.frame_rate);
    for (int f = 0; f < n; ++f) {
      const Transform& frame = world[f * nj + foot.joint];
      const double h = LowestPoint(foot, frame);
      lowest_per_frame[f] = std::min(lowest_per_frame[f], h);
      samples.push_back(
          {frame.translation.x(), frame.translation.y(), h, track.speed[f] < options.rest_speed});
    }
  }

  std::vector<std::uint8_t> use(samples.size());
  std::vector<double> resting;
  for (const Sample& s : samples) {
    if (s.resting) resting.push_back(s.h);
  }
  // the lowest the feet reach, after a 3-frame median so that a single glitched frame does not
  // decide: the floor of a capture in which no foot rests
  const auto lowest_floor = [&] {
    double lowest = std::numeric_limits<double>::infinity();
    for (int f = 0; f < n; ++f) {
      double w[3] = {lowest_per_frame[std::max(f - 1, 0)], lowest_per_frame[f],
                     lowest_per_frame[std::min(f + 1, n - 1)]};
      std::sort(w, w + 3);
      lowest = std::min(lowest, w[1]);
    }
    Floor flat;
    flat.height = lowest;
    flat.level = Transform{Quat::Identity(), Vec3(0, 0, -lowest)};
    return flat;
  };
  if (resting.empty()) return lowest_floor();
  // a first, flat estimate low among the resting samples (a foot may also rest in the air, at the
  // top of a dangle or on a step), then the plane through those near it, refitted to the samples
  // near the plane so that the slope can take in what a flat band missed
  Plane plane;
  plane.a = Percentile(resting, 0.25);
  for (int iteration = 0; iteration < 4; ++iteration) {
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const Sample& s = samples[i];
      use[i] = s.resting && std::abs(s.h - plane.At(s.x, s.y)) < options.rest_height;
    }
    if (std::count(use.begin(), use.end(), 1) == 0) break;
    plane = FitPlane(samples, use, options.slope_ridge);
    if (std::atan(std::hypot(plane.b, plane.c)) > options.max_tilt) {
      // steeper than a calibration error: a ramp or stairs, kept as captured; the flat level
      // of the samples fitted
      plane = FitPlane(samples, use, options.slope_ridge, /*flat=*/true);
    }
  }
  double sum = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!use[i]) continue;
    const double r = samples[i].h - plane.At(samples[i].x, samples[i].y);
    sum += r * r;
    ++floor.stance_samples;
  }
  floor.spread = floor.stance_samples > 0 ? std::sqrt(sum / floor.stance_samples) : 0.0;
  // feet that rest in the air (a dangle turning at the ends of its swing) are no floor: one the
  // feet pass well below (a stance's heel strike dips millimetres) is the lowest they reach
  double deepest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const std::size_t frame = i % static_cast<std::size_t>(n);
    const double w[3] = {samples[i - std::min<std::size_t>(frame, 1)].h, samples[i].h,
                         samples[i + (frame + 1 < static_cast<std::size_t>(n) ? 1 : 0)].h};
    const double median = std::max(std::min(w[0], w[1]), std::min(std::max(w[0], w[1]), w[2]));
    deepest = std::min(deepest, median - plane.At(samples[i].x, samples[i].y));
  }
  if (floor.stance_samples == 0 || deepest < -kDeepestBelow) return lowest_floor();
  floor.height = plane.a;
  const Vec3 normal = Vec3(-plane.b, -plane.c, 1).normalized();
  floor.tilt = std::acos(std::clamp(normal.z(), -1.0, 1.0));
  // turn the plane's normal up about the point of the plane under the stance's centre, then put
  // that point on z = 0
  const Quat turn = Quat::FromTwoVectors(normal, Vec3::UnitZ());
  const Vec3 pivot(plane.x0, plane.y0, plane.a);
  floor.level = Transform{turn, Vec3(plane.x0, plane.y0, 0) - turn * pivot};
  return floor;
}

void MoveMotion(Motion& motion, const Transform& move) {
  auto t = motion.translation_frames();
  auto r = motion.rotation_frames();
  for (int f = 0; f < motion.num_frames; ++f) {
    const Transform moved = move * Transform{r(f, 0), t(f, 0)};
    t(f, 0) = moved.translation;
    r(f, 0) = moved.rotation.normalized();
  }
}

namespace {

// Turns a leg so that its ankle (the foot body's joint) moves by `lift` [m] along z (SolveTwoBone
// about the knee's hinge, or the leg's bending axis), then the foot back to its world rotation.
// `world` is scratch (njoints). Returns how far from the target the ankle ended (0 unless out of
// reach).
double LiftAnkle(const Skeleton& sk, const Body& thigh, const Body& shank, const Body& foot,
                 double lift, Pose& pose, std::vector<Transform>& world) {
  const auto fk = [&] { ForwardKinematics(sk, pose.translations, pose.rotations, world); };
  // a world rotation of joint j (and all below it) about its own origin
  const auto turn = [&](int j, const Quat& d) {
    const int p = sk.parents[j];
    const Quat parent = p < 0 ? Quat::Identity() : world[p].rotation;
    pose.rotations[j] = (parent.conjugate() * d * world[j].rotation).normalized();
    fk();
  };
  fk();
  const Vec3 hip = world[thigh.joint].translation;
  const Vec3 knee = world[shank.joint].translation;
  const Vec3 ankle = world[foot.joint].translation;
  const Quat foot_w = world[foot.joint].rotation;
  const Vec3 target = ankle + Vec3(0, 0, lift);

  Vec3 axis = world[shank.joint].rotation * shank.hinge_axis;
  if (shank.kind != BodyJointKind::kHinge) {
    const Vec3 bend = (hip - knee).cross(ankle - knee);
    axis =
        bend.norm() > 1e-9 ? Vec3(bend.normalized()) : world[shank.joint].rotation * Vec3::UnitX();
  }
  const TwoBoneTurns turns = SolveTwoBone(hip, knee, ankle, axis, target);
  turn(shank.joint, turns.knee);
  turn(thigh.joint, turns.hip);
  // the foot's own rotation back
  const int fp = sk.parents[foot.joint];
  pose.rotations[foot.joint] = (world[fp].rotation.conjugate() * foot_w).normalized();
  fk();
  return (world[foot.joint].translation - target).norm();
}

}  // namespace

Planting PlantFeet(const BodyModel& model, Motion& motion, const FloorOptions& options,
                   double blend) {
  Planting out;
  const int n = motion.num_frames;
  if (n == 0) return out;
  const std::vector<Transform> world = ForwardKinematicsClip(motion);
  const std::size_t nj = motion.num_joints();
  const int blend_frames = std::max(1, static_cast<int>(std::lround(blend * motion.frame_rate)));
  const int min_stance = std::max(2, static_cast<int>(std::lround(0.05 * motion.frame_rate)));
  std::vector<double> lift[2];
  for (int side = 0; side < 2; ++side) {
    const Body& foot = model.body(kFeet[side]);
    const internal::FootTrack track =
        internal::TrackFoot(motion.skeleton, foot, world, n, motion.frame_rate);
    std::vector<double> height(n);
    std::vector<std::uint8_t> rest(n);
    for (int f = 0; f < n; ++f) {
      height[f] = LowestPoint(foot, world[f * nj + foot.joint]);
      rest[f] = track.speed[f] < options.rest_speed && std::abs(height[f]) < options.rest_height;
    }
    // stances: gaps of a frame or two closed, blips shorter than 50 ms dropped
    for (int f = 1; f + 1 < n; ++f) {
      if (!rest[f] && rest[f - 1] && (rest[f + 1] || (f + 2 < n && rest[f + 2]))) rest[f] = 1;
    }
    for (int f = 0; f < n;) {
      int e = f;
      while (e < n && rest[e] == rest[f]) ++e;
      if (rest[f] && e - f < min_stance) std::fill(rest.begin() + f, rest.begin() + e, 0);
      f = e;
    }
    // in a stance the lowest point goes to the floor, its height averaged over 40 ms of the
    // stance (a capture's foot jitters by a millimetre a frame, which lifting frame by frame would
    // put into the ankle's velocity); around it the change fades out
    const int half = std::max(1, static_cast<int>(std::lround(0.02 * motion.frame_rate)));
    std::vector<double> smooth(height);
    for (int f = 0; f < n;) {
      int e = f;
      while (e < n && rest[e] == rest[f]) ++e;
      if (rest[f]) {
        for (int g = f; g < e; ++g) {
          const int lo = std::max(f, g - half), hi = std::min(e - 1, g + half);
          double sum = 0;
          for (int k = lo; k <= hi; ++k) sum += height[k];
          smooth[g] = sum / (hi - lo + 1);
        }
      }
      f = e;
    }
    height = std::move(smooth);
    lift[side].assign(n, 0.0);
    int last = -1;  // the last stance frame seen
    std::vector<int> next(n, -1);
    for (int f = n - 1, upcoming = -1; f >= 0; --f) {
      if (rest[f]) upcoming = f;
      next[f] = upcoming;
    }
    const auto fade = [&](int distance) {
      const double x = std::clamp(1.0 - static_cast<double>(distance) / blend_frames, 0.0, 1.0);
      return x * x * (3 - 2 * x);
    };
    for (int f = 0; f < n; ++f) {
      if (rest[f]) {
        lift[side][f] = -height[f];
        last = f;
        ++out.stance_frames[side];
        continue;
      }
      const double wp = last >= 0 ? fade(f - last) : 0.0;
      const double wn = next[f] >= 0 ? fade(next[f] - f) : 0.0;
      const double sum =
          (last >= 0 ? wp * -height[last] : 0.0) + (next[f] >= 0 ? wn * -height[next[f]] : 0.0);
      lift[side][f] = sum / std::max(1.0, wp + wn);
    }
    for (int f = 0; f < n; ++f) {
      out.max_correction = std::max(out.max_correction, std::abs(lift[side][f]));
    }
    // a swinging foot clears the floor: the clearance grows with the foot's speed (its slowest
    // point's, so a foot rolling over its heel or toes is not lifted), smoothed over 40 ms so
    // that a frame's speed noise does not reach the ankle
    std::vector<double> clear(n, 0.0);
    const double ramp = std::max(1e-6, 0.5 * options.swing_speed);
    for (int f = 0; f < n; ++f) {
      const double x = std::clamp((track.speed[f] - ramp) / ramp, 0.0, 1.0);
      const double wanted = options.swing_clearance * x * x * (3 - 2 * x);
      clear[f] = std::max(0.0, wanted - (height[f] + lift[side][f]));
    }
    // widened by the window before it is averaged over it, so that no frame gets less than it
    // needs
    std::vector<double> wide(n, 0.0);
    for (int f = 0; f < n; ++f) {
      if (rest[f]) continue;
      for (int k = std::max(0, f - half); k <= std::min(n - 1, f + half); ++k) {
        if (!rest[k]) wide[f] = std::max(wide[f], clear[k]);
      }
    }
    for (int f = 0; f < n; ++f) {
      if (rest[f]) continue;
      double sum = 0;
      int count = 0;
      for (int k = std::max(0, f - half); k <= std::min(n - 1, f + half); ++k, ++count) {
        sum += rest[k] ? clear[f] : wide[k];
      }
      const double raise = sum / count;
      if (raise > 1e-4) ++out.lifted_swing_frames[side];
      out.max_swing_lift = std::max(out.max_swing_lift, raise);
      lift[side][f] += raise;
    }
  }

  std::vector<Transform> scratch(nj);
  auto r = motion.rotation_frames();
  Pose pose;
  for (int f = 0; f < n; ++f) {
    if (std::abs(lift[0][f]) < 1e-5 && std::abs(lift[1][f]) < 1e-5) continue;
    pose = motion.frame(f);
    for (int side = 0; side < 2; ++side) {
      if (std::abs(lift[side][f]) < 1e-5) continue;
      const bool left = side == 0;
      const double miss =
          LiftAnkle(motion.skeleton, model.body(left ? Segment::kThighLeft : Segment::kThighRight),
                    model.body(left ? Segment::kShankLeft : Segment::kShankRight),
                    model.body(kFeet[side]), lift[side][f], pose, scratch);
      out.max_miss = std::max(out.max_miss, miss);
    }
    for (int j = 0; j < motion.num_joints(); ++j) r(f, j) = pose.rotations[j];
  }
  return out;
}

void FootHeights(const BodyModel& model, std::span<const Transform> joints_w, double& left,
                 double& right) {
  const Body& l = model.body(Segment::kFootLeft);
  const Body& r = model.body(Segment::kFootRight);
  left = LowestPoint(l, joints_w[l.joint]);
  right = LowestPoint(r, joints_w[r.joint]);
}

FootContacts DetectFootContacts(const BodyModel& model, const Motion& motion, double height) {
  FootContacts contacts;
  contacts.left.resize(motion.num_frames);
  contacts.right.resize(motion.num_frames);
  std::vector<Transform> world(motion.num_joints());
  const auto t = motion.translation_frames();
  const auto r = motion.rotation_frames();
  for (int f = 0; f < motion.num_frames; ++f) {
    ForwardKinematics(motion.skeleton, t[f], r[f], world);
    double left = 0, right = 0;
    FootHeights(model, world, left, right);
    contacts.left[f] = left <= height;
    contacts.right[f] = right <= height;
  }
  return contacts;
}

double FootContacts::LongestFlight(double frame_rate) const {
  int longest = 0, run = 0;
  for (std::size_t f = 0; f < left.size(); ++f) {
    run = left[f] || right[f] ? 0 : run + 1;
    longest = std::max(longest, run);
  }
  return longest / frame_rate;
}

}  // namespace tandem::anim
