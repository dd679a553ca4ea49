#include "tandem/cipc/synth.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace tandem::cipc {
namespace {

Error PlanError(std::string where, std::string why) {
  return Error{
      .what = "cannot plan the interaction", .where = std::move(where), .why = std::move(why)};
}

}  // namespace

CipcReference MakeCipcReference(const PairCapture& capture, const CipcFit& fit) {
  CipcReference r{.model = fit.model,
                  .keyframes = fit.keyframes,
                  .frame_rate = capture.frame_rate,
                  .start = fit.states.front()};
  r.captured_distance.resize(capture.num_frames);
  for (int k = 0; k < capture.num_frames; ++k) {
    r.captured_distance[k] = (capture.com[1][k] - capture.com[0][k]).norm();
  }
  return r;
}

Status ValidatePlannerOptions(const PlannerOptions& o) {
  if (!std::isfinite(o.distance_offset)) return PlanError("distance_offset", "must be finite");
  if (!std::isfinite(o.turn_offset)) return PlanError("turn_offset", "must be finite");
  if (!(o.horizon > 0) || !std::isfinite(o.horizon)) {
    return PlanError("horizon", fmt::format("must be > 0 s, is {}", o.horizon));
  }
  if (!(o.regularization >= 0) || !std::isfinite(o.regularization)) {
    return PlanError("regularization", fmt::format("must be >= 0, is {}", o.regularization));
  }
  if (!(o.max_adjustment >= 0) || !std::isfinite(o.max_adjustment)) {
    return PlanError("max_adjustment", fmt::format("must be >= 0 m, is {}", o.max_adjustment));
  }
  return {};
}

Result<InteractionPlanner> InteractionPlanner::Create(CipcReference reference,
                                                      const PlannerOptions& options) {
  if (auto st = ValidatePlannerOptions(options); !st) return st.error();
  if (reference.keyframes.empty()) return PlanError("reference", "has no keyframes");
  for (std::size_t j = 1; j < reference.keyframes.size(); ++j) {
    if (!(reference.keyframes[j].time > reference.keyframes[j - 1].time)) {
      return PlanError(fmt::format("keyframe {}", j), "times must increase");
    }
  }
  if (reference.num_frames() < 2) {
    return PlanError("reference", "needs the captured distance of at least 2 frames");
  }
  if (!(reference.frame_rate > 0) || !std::isfinite(reference.frame_rate)) {
    return PlanError("reference",
                     fmt::format("frame rate must be > 0, is {}", reference.frame_rate));
  }
  return InteractionPlanner(std::move(reference), options);
}

InteractionPlanner::InteractionPlanner(CipcReference reference, const PlannerOptions& options)
    : reference_(std::move(reference)), options_(options) {
  dt_ = 1.0 / reference_.frame_rate;
  horizon_frames_ = std::max(1, static_cast<int>(std::lround(options_.horizon / dt_)));
  EditKeyframes();
  current_.frame = 0;
  current_.state = reference_.start;
  Describe(current_);
}

void InteractionPlanner::SetOffsets(double distance_offset, double turn_offset) {
  options_.distance_offset = std::isfinite(distance_offset) ? distance_offset : 0.0;
  options_.turn_offset = std::isfinite(turn_offset) ? turn_offset : 0.0;
  EditKeyframes();
  current_.desired_distance = Target(current_.frame);
}

void InteractionPlanner::EditKeyframes() {
  edited_ = reference_.keyframes;
  for (CipcKeyframe& k : edited_) {
    for (InteractionParams& p : k.params) {
      // Section 6: d̂ + D; θ̂̇ + W if θ̂̇ >= 0, else θ̂̇ − W (per keyframe, then interpolated)
      p.desired_distance += options_.distance_offset;
      p.desired_angular_velocity +=
          p.desired_angular_velocity >= 0 ? options_.turn_offset : -options_.turn_offset;
    }
  }
}

std::array<InteractionParams, 2> InteractionPlanner::ParamsAt(int frame, double adjustment) const {
  std::array<InteractionParams, 2> p = SampleKeyframes(edited_, frame * dt_);
  for (InteractionParams& c : p) c.desired_distance += adjustment;
  return p;
}

double InteractionPlanner::Target(int frame) const {
  const int n = reference_.num_frames();
  return reference_.captured_distance[std::clamp(frame, 0, n - 1)] + options_.distance_offset;
}

void InteractionPlanner::Describe(PlannedFrame& f) const {
  for (int c = 0; c < 2; ++c) f.com[c] = f.state.pendulums[c].Com(reference_.model.pendulums[c]);
  for (int c = 0; c < 2; ++c) f.local[c] = MakeLocalFrame(f.com[c], f.com[1 - c]);
  f.distance = f.local[0].distance;
  f.desired_distance = Target(f.frame);
}

void InteractionPlanner::Predict(double adjustment, std::vector<double>& residuals) const {
  residuals.clear();
  CipcState s = current_.state;
  const CipcModel& m = reference_.model;
  for (int k = current_.frame; k < current_.frame + horizon_frames_; ++k) {
    StepCipc(m, ParamsAt(k, adjustment), dt_, s);
    const double d =
        (s.pendulums[1].Com(m.pendulums[1]) - s.pendulums[0].Com(m.pendulums[0])).norm();
    residuals.push_back(Target(k + 1) - d);
  }
}

double InteractionPlanner::Optimize() {
  // one Gauss-Newton step on Eq. 7 about the last frame's Δ (a linearization point only: the
  // minimizer does not depend on it while d^p is linear in Δ)
  const double h = 1e-3;  // [m] forward-difference step
  const double a0 = last_adjustment_;
  Predict(a0, r0_);
  Predict(a0 + h, r1_);
  const double lambda2 = options_.regularization * options_.regularization;
  double jtj = lambda2;
  double jtr = lambda2 * a0;
  for (std::size_t k = 0; k < r0_.size(); ++k) {
    const double j = (r1_[k] - r0_[k]) / h;
    jtj += j * j;
    jtr += j * r0_[k];
  }
  if (!(jtj > 1e-12) || !std::isfinite(jtr)) return 0.0;
  return std::clamp(a0 - jtr / jtj, -options_.max_adjustment, options_.max_adjustment);
}

const PlannedFrame& InteractionPlanner::Step() {
  // within the last horizon of the capture the targets ahead are unknown (the held last
  // distance is no prediction of them): keep the last Δd̂
  const bool ahead_known = current_.frame + horizon_frames_ < reference_.num_frames();
  const double adjustment = !options_.online_optimization ? 0.0
                            : ahead_known                 ? Optimize()
                                                          : last_adjustment_;
  last_adjustment_ = adjustment;
  current_.adjustment = adjustment;
  current_.params = ParamsAt(current_.frame, adjustment);
  StepCipc(reference_.model, current_.params, dt_, current_.state);
  ++current_.frame;
  Describe(current_);
  return current_;
}

Result<PlanResult> PlanInteraction(const CipcReference& reference, const PlannerOptions& options) {
  auto planner = InteractionPlanner::Create(reference, options);
  if (!planner) return planner.error();
  const int n = reference.num_frames();
  PlanResult out;
  out.frames.reserve(n);
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    if (i > 0) planner->Step();
    out.frames.push_back(planner->current());
    const PlannedFrame& f = out.frames.back();
    const double e = f.distance - f.desired_distance;
    sum += e * e;
    for (const PlanarPendulum& p : f.state.pendulums) {
      for (const models::CartPendulumState& a : p.axes) {
        out.max_lean_rad = std::max(out.max_lean_rad, std::abs(a.angle));
      }
    }
    if (!std::isfinite(e) || !(out.max_lean_rad < 0.5 * kPi)) {
      return PlanError(fmt::format("frame {} ({:.2f} s)", i, i / reference.frame_rate),
                       "a pendulum fell over (lean beyond 90 degrees); the edits ask for more "
                       "than the coupled pendulums can do");
    }
  }
  out.distance_rms_m = std::sqrt(sum / n);
  return out;
}

}  // namespace tandem::cipc
