#include "tandem/cipc/fit.h"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>

#include "tandem/core/assert.h"

namespace tandem::cipc {
namespace {

constexpr int kParamsPerKeyframe = 4;  // (d̂, θ̂̇) per character

InteractionParams Lerp(const InteractionParams& a, const InteractionParams& b, double w) {
  return {.desired_distance = a.desired_distance + w * (b.desired_distance - a.desired_distance),
          .desired_angular_velocity = a.desired_angular_velocity +
                                      w * (b.desired_angular_velocity - a.desired_angular_velocity),
          .feedforward_forward =
              a.feedforward_forward + w * (b.feedforward_forward - a.feedforward_forward),
          .feedforward_lateral =
              a.feedforward_lateral + w * (b.feedforward_lateral - a.feedforward_lateral)};
}

// Everything one simulation of a frame range needs; keyframes are uniform in time.
struct Simulator {
  const PairCapture& capture;
  const CipcModel& model;
  double interval;  // [s] between keyframes
  double dt;        // [s] one capture frame

  std::array<InteractionParams, 2> At(const std::vector<CipcKeyframe>& keys, int frame) const {
    const double t = frame * dt;
    const int last = static_cast<int>(keys.size()) - 1;
    const int j = std::clamp(static_cast<int>(std::floor(t / interval)), 0, last);
    if (j == last) return keys[last].params;
    const double w = std::clamp((t - keys[j].time) / interval, 0.0, 1.0);
    return {Lerp(keys[j].params[0], keys[j + 1].params[0], w),
            Lerp(keys[j].params[1], keys[j + 1].params[1], w)};
  }

  // Steps from `state` at frame `from` to frame `to`, calling visit(frame, state) after each step.
  template <typename Visit>
  void Run(const std::vector<CipcKeyframe>& keys, int from, int to, CipcState& state,
           Visit&& visit) const {
    for (int k = from; k < to; ++k) {
      StepCipc(model, At(keys, k), dt, state);
      visit(k + 1, state);
    }
  }
};

// Eq. 6 over one stage's window, as Ceres residuals: per scored frame the two characters'
// ground-projected COM errors (4 numbers), then the regularization of each free parameter.
class StageCost {
 public:
  StageCost(const Simulator& sim, std::vector<CipcKeyframe>& keys,
            const std::vector<CipcKeyframe>& initial, int first_free, int num_free, int from,
            int to, const CipcState& start, double regularization, double lean_weight,
            long& simulated)
      : sim_(sim),
        keys_(keys),
        initial_(initial),
        first_free_(first_free),
        num_free_(num_free),
        from_(from),
        to_(to),
        start_(start),
        regularization_(regularization),
        lean_weight_(lean_weight),
        simulated_(simulated) {}

  int num_residuals() const {
    return (lean_weight_ > 0 ? 8 : 4) * (to_ - from_) + kParamsPerKeyframe * num_free_;
  }

  bool operator()(double const* const* parameters, double* residuals) const {
    const double* p = parameters[0];
    // a private copy of the keyframes with this evaluation's free values
    std::vector<CipcKeyframe>& keys = scratch_;
    keys = keys_;
    for (int i = 0; i < num_free_; ++i) Unpack(p + kParamsPerKeyframe * i, keys[first_free_ + i]);
    CipcState state = start_;
    double* r = residuals;
    bool finite = true;
    sim_.Run(keys, from_, to_, state, [&](int frame, const CipcState& s) {
      for (int c = 0; c < 2; ++c) {
        const Vec2 e = sim_.capture.com[c][frame] - s.pendulums[c].Com(sim_.model.pendulums[c]);
        *r++ = e.x();
        *r++ = e.y();
        finite = finite && e.allFinite();
      }
      if (lean_weight_ > 0) {
        for (int c = 0; c < 2; ++c) {
          for (int a = 0; a < 2; ++a) *r++ = lean_weight_ * s.pendulums[c].axes[a].angle;
        }
      }
    });
    simulated_ += to_ - from_;
    for (int i = 0; i < num_free_; ++i) {
      for (int c = 0; c < 2; ++c) {
        const InteractionParams& now = keys[first_free_ + i].params[c];
        const InteractionParams& init = initial_[first_free_ + i].params[c];
        *r++ = regularization_ * (now.desired_distance - init.desired_distance);
        *r++ = regularization_ * (now.desired_angular_velocity - init.desired_angular_velocity);
      }
    }
    return finite;  // a diverged pendulum is a failed evaluation: Ceres shrinks its step
  }

  static void Pack(const CipcKeyframe& key, double* p) {
    for (int c = 0; c < 2; ++c) {
      p[2 * c] = key.params[c].desired_distance;
      p[2 * c + 1] = key.params[c].desired_angular_velocity;
    }
  }
  static void Unpack(const double* p, CipcKeyframe& key) {
    for (int c = 0; c < 2; ++c) {
      key.params[c].desired_distance = p[2 * c];
      key.params[c].desired_angular_velocity = p[2 * c + 1];
    }
  }

 private:
  const Simulator& sim_;
  const std::vector<CipcKeyframe>& keys_;
  const std::vector<CipcKeyframe>& initial_;
  int first_free_;
  int num_free_;
  int from_;
  int to_;
  CipcState start_;
  double regularization_;
  double lean_weight_;
  long& simulated_;
  mutable std::vector<CipcKeyframe> scratch_;
};

// [m/s] captured COM velocity at every frame: central differences over ±2 frames (±1 at ends).
std::vector<Vec2> CapturedVelocity(const std::vector<Vec2>& com, double frame_rate) {
  const int n = static_cast<int>(com.size());
  std::vector<Vec2> v(n, Vec2::Zero());
  const int h = 2;
  for (int k = 0; k < n; ++k) {
    const int a = std::max(0, k - h);
    const int b = std::min(n - 1, k + h);
    if (b > a) v[k] = (com[b] - com[a]) * frame_rate / (b - a);
  }
  return v;
}

// Keyframes from the capture alone (Fig. 4a): d̂ and θ̂̇ are the captured distance and angular
// velocity, k2 and k4 the captured velocity along v_f and v_l, each averaged over the keyframe's
// interval, so α and β start as the captured velocity in the captured local frame.
std::vector<CipcKeyframe> InitialKeyframes(const PairCapture& capture, const CipcModel& model,
                                           double interval) {
  const int n = capture.num_frames;
  const double duration = capture.duration();
  const int count = static_cast<int>(std::ceil(duration / interval - 1e-9)) + 1;
  std::array<std::vector<Vec2>, 2> velocity{CapturedVelocity(capture.com[0], capture.frame_rate),
                                            CapturedVelocity(capture.com[1], capture.frame_rate)};
  std::vector<CipcKeyframe> keys(count);
  for (int j = 0; j < count; ++j) {
    keys[j].time = j * interval;
    const double centre = keys[j].time;
    const int lo = std::clamp(
        static_cast<int>(std::lround((centre - 0.5 * interval) * capture.frame_rate)), 0, n - 1);
    const int hi = std::clamp(
        static_cast<int>(std::lround((centre + 0.5 * interval) * capture.frame_rate)), 0, n - 1);
    for (int c = 0; c < 2; ++c) {
      InteractionParams sum{.desired_distance = 0};
      for (int k = lo; k <= hi; ++k) {
        const LocalFrame f = MakeLocalFrame(capture.com[c][k], capture.com[1 - c][k]);
        const double radius = std::max(0.5 * f.distance, model.gains.min_radius);
        sum.desired_distance += f.distance;
        sum.desired_angular_velocity += velocity[c][k].dot(f.lateral) / radius;
        sum.feedforward_forward += velocity[c][k].dot(f.forward);
        sum.feedforward_lateral += velocity[c][k].dot(f.lateral);
      }
      const double m = hi - lo + 1;
      keys[j].params[c] = {.desired_distance = sum.desired_distance / m,
                           .desired_angular_velocity = sum.desired_angular_velocity / m,
                           .feedforward_forward = sum.feedforward_forward / m,
                           .feedforward_lateral = sum.feedforward_lateral / m};
    }
  }
  return keys;
}

// The pendulums at the first frame: point masses at the captured COMs with the captured
// velocity, each leaning as far as the captured COM acceleration needs (ẍ = g tan φ for the
// point mass of a balanced pendulum), the cart under that lean.
CipcState StartState(const PairCapture& capture, const CipcModel& model) {
  const int n = capture.num_frames;
  const int h = std::clamp(static_cast<int>(std::lround(0.05 * capture.frame_rate)), 1,
                           std::max(1, (n - 1) / 2));
  CipcState state;
  for (int c = 0; c < 2; ++c) {
    const std::vector<Vec2>& x = capture.com[c];
    const Vec2 v0 = (x[h] - x[0]) * capture.frame_rate / h;
    const Vec2 v1 = n > 2 * h ? Vec2((x[2 * h] - x[h]) * capture.frame_rate / h) : v0;
    const Vec2 acc = (v1 - v0) * capture.frame_rate / h;
    const models::CartPendulumParams& p = model.pendulums[c];
    for (int a = 0; a < 2; ++a) {
      const double lean = std::atan(std::clamp(acc[a] / p.gravity, -0.3, 0.3));
      state.pendulums[c].axes[a] = {.position = x[0][a] - p.length * std::sin(lean),
                                    .velocity = v0[a],
                                    .angle = lean,
                                    .angular_velocity = 0};
    }
  }
  return state;
}

}  // namespace

CipcSpec DefaultCipcSpec(const PairCapture& capture, double total_mass,
                         double pendulum_mass_fraction) {
  CipcSpec spec;
  for (int c = 0; c < 2; ++c) {
    spec.pendulums[c] = {.cart_mass = total_mass * (1 - pendulum_mass_fraction),
                         .pendulum_mass = total_mass * pendulum_mass_fraction,
                         .length = capture.mean_com_height[c]};
  }
  return spec;
}

std::array<InteractionParams, 2> SampleKeyframes(const std::vector<CipcKeyframe>& keyframes,
                                                 double t) {
  TANDEM_ASSERT(!keyframes.empty(), "SampleKeyframes needs keyframes");
  if (t <= keyframes.front().time) return keyframes.front().params;
  if (t >= keyframes.back().time) return keyframes.back().params;
  const auto next = std::upper_bound(keyframes.begin(), keyframes.end(), t,
                                     [](double v, const CipcKeyframe& k) { return v < k.time; });
  const CipcKeyframe& b = *next;
  const CipcKeyframe& a = *(next - 1);
  const double w = (t - a.time) / (b.time - a.time);
  return {Lerp(a.params[0], b.params[0], w), Lerp(a.params[1], b.params[1], w)};
}

Result<CipcFit> FitCipc(const PairCapture& capture, const CipcModel& model,
                        const FitOptions& options, const FitProgress& progress) {
  const auto bad = [](std::string field, std::string why) {
    return Error{.what = "cannot fit the CIPC", .where = std::move(field), .why = std::move(why)};
  };
  if (!(options.keyframe_interval > 0)) return bad("keyframe_interval", "must be > 0");
  if (options.stage_keyframes < 1) return bad("stage_keyframes", "must be >= 1");
  if (options.window_keyframes < options.stage_keyframes) {
    return bad("window_keyframes", "must be >= stage_keyframes");
  }
  if (options.max_iterations < 1) return bad("max_iterations", "must be >= 1");
  if (!(options.regularization >= 0)) return bad("regularization", "must be >= 0");
  if (capture.num_frames < 2 || !(capture.frame_rate > 0)) {
    return bad("capture", "needs at least 2 frames and a positive frame rate");
  }

  const auto wall_start = std::chrono::steady_clock::now();
  const auto thread_cpu = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
  };
  const double cpu_start = thread_cpu();
  const Simulator sim{capture, model, options.keyframe_interval, 1.0 / capture.frame_rate};
  const int n = capture.num_frames;
  const auto frame_of = [&](double t) {
    return std::clamp(static_cast<int>(std::lround(t * capture.frame_rate)), 0, n - 1);
  };

  CipcFit fit;
  fit.model = model;
  const std::vector<CipcKeyframe> initial =
      InitialKeyframes(capture, model, options.keyframe_interval);
  fit.keyframes = initial;
  const int count = static_cast<int>(initial.size());

  // the multi-stage scheme of Fig. 7
  if (options.optimize) {
    CipcState frozen =
        StartState(capture, model);  // state at the last frozen keyframe, frozen_frame
    int frozen_frame = 0;
    for (int f = 0; f < count; ++f) {
      const int num_free = std::min(options.stage_keyframes, count - f);
      const int from = frozen_frame;
      // scored: keyframes f .. f + window_keyframes − 1 (Fig. 7: s_f .. s_f+4 for a window of 5)
      const int to = frame_of((f + options.window_keyframes - 1) * options.keyframe_interval);
      if (to > from) {
        std::vector<double> x(kParamsPerKeyframe * num_free);
        for (int i = 0; i < num_free; ++i) {
          StageCost::Pack(fit.keyframes[f + i], x.data() + kParamsPerKeyframe * i);
        }
        auto* functor =
            new StageCost(sim, fit.keyframes, initial, f, num_free, from, to, frozen,
                          options.regularization, options.lean_weight, fit.simulated_frames);
        auto* cost = new ceres::DynamicNumericDiffCostFunction<StageCost, ceres::FORWARD>(functor);
        cost->AddParameterBlock(static_cast<int>(x.size()));
        cost->SetNumResiduals(functor->num_residuals());
        ceres::Problem problem;
        problem.AddResidualBlock(cost, nullptr, x.data());
        ceres::Solver::Options solver;
        solver.linear_solver_type = ceres::DENSE_QR;
        solver.max_num_iterations = options.max_iterations;
        solver.num_threads = 1;
        solver.logging_type = ceres::SILENT;
        solver.minimizer_progress_to_stdout = false;
        solver.function_tolerance = 1e-7;
        solver.parameter_tolerance = 1e-7;
        ceres::Solver::Summary summary;
        ceres::Solve(solver, &problem, &summary);
        for (int i = 0; i < num_free; ++i) {
          StageCost::Unpack(x.data() + kParamsPerKeyframe * i, fit.keyframes[f + i]);
        }
      }
      // keyframe f is final now: advance the frozen state to it
      const int next_frozen = frame_of(f * options.keyframe_interval);
      sim.Run(fit.keyframes, frozen_frame, next_frozen, frozen, [](int, const CipcState&) {});
      fit.simulated_frames += next_frozen - frozen_frame;
      frozen_frame = next_frozen;
      ++fit.stages;
      if (progress) progress(f + 1, count);
    }
  }

  // the reference coupled pendulum trajectory and the figures of Eq. 6
  int fell_at = -1;  // first frame where a pendulum is not upright any more (|φ| > 1 rad)
  const auto score = [&](const std::vector<CipcKeyframe>& keys, std::vector<CipcState>* states,
                         std::array<double, 2>& rms, std::array<double, 2>* max) {
    CipcState state = StartState(capture, model);
    std::array<double, 2> sum{};
    std::array<double, 2> worst{};
    const auto visit = [&](int frame, const CipcState& s) {
      if (states) (*states)[frame] = s;
      for (int c = 0; c < 2; ++c) {
        const double e = (capture.com[c][frame] - s.pendulums[c].Com(model.pendulums[c])).norm();
        sum[c] += std::isfinite(e) ? e * e : 1e6;
        worst[c] = std::max(worst[c], std::isfinite(e) ? e : 1e3);
        for (const models::CartPendulumState& a : s.pendulums[c].axes) {
          if (states && fell_at < 0 && !(std::abs(a.angle) < 1.0)) fell_at = frame;
        }
      }
    };
    visit(0, state);
    sim.Run(keys, 0, n - 1, state, visit);
    for (int c = 0; c < 2; ++c) rms[c] = std::sqrt(sum[c] / n);
    if (max) *max = worst;
  };
  score(initial, nullptr, fit.initial_com_rms_m, nullptr);
  fit.states.resize(n);
  score(fit.keyframes, &fit.states, fit.com_rms_m, &fit.com_max_m);
  if (fell_at >= 0) {
    return Error{.what = "cannot fit the CIPC",
                 .where = fmt::format("{} and {} at {:.2f} s", capture.names[0], capture.names[1],
                                      fell_at / capture.frame_rate),
                 .why =
                     "a pendulum fell over (lean beyond 1 rad) and the fit could not recover; "
                     "a larger min_radius or smaller gains make the coupling gentler"};
  }
  for (int c = 0; c < 2; ++c) {
    fit.pendulum_com[c].resize(n);
    for (int k = 0; k < n; ++k) {
      fit.pendulum_com[c][k] = fit.states[k].pendulums[c].Com(model.pendulums[c]);
    }
  }
  fit.fit_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  fit.fit_cpu_seconds = thread_cpu() - cpu_start;
  fit.realtime_factor = fit.fit_seconds > 0 ? capture.duration() / fit.fit_seconds : 0.0;
  return fit;
}

}  // namespace tandem::cipc
