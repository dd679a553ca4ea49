// Where in the example the performance is (paper 1, section 3: "the example pose q_exp is the
// frame of the recognized example at the matched phase"), as an example time that advances with
// the performance, for the LS policy's q_exp (control/ls_policy.h).
//
// The recognizer's matched frame (Recognition::example_frame) is the nearest example frame in
// the action's PCA subspace, frame by frame. On its own it is a poor clock: it jumps between
// near frames (the example passes close to the same pose more than once: a raise and the
// lowering after it, each swing of a wave), stalls where the example holds still, and is only
// there while the action is recognized. ExampleClock turns it into a clock:
//
//   each frame the action is recognized, its matched example time joins a window of the last
//   `window` seconds of matches; the estimate is the median of the window's matches, each
//   carried forward to now at the current tempo (the median, since a third or more of the
//   matches can be in the wrong part of the example);
//   to lock on, the window must hold min_votes matches (until then, the fallback below), and
//   the clock then starts at the estimate with rate 1;
//   locked on (an alpha-beta tracker of time and tempo):
//     predicted = time + rate dt                     (rate: example s per performance s)
//     e = estimate - predicted
//     |e| <= gate:  time = predicted + gain e,  rate = clamp(rate + rate_gain e / dt,
//                                                            min_rate, max_rate)
//     |e| >  gate:  time = predicted; after relock_frames such frames in a row it locks on
//                   again at the estimate (the performer really is elsewhere: started over)
//     time never falls more than max_backward below the latest it reached since it locked on,
//     and stays inside the action's part of the example;
//   while not recognized (the fallback): time keeps advancing at the last tempo for `coast`
//   seconds (the lock is kept: a dropout of the recognizer's hold inside a performance), then
//   at fallback_rate (1: the example's own clock, as the LS policy ran before; 0: hold), and
//   the lock is lost.
//
// PhaseFollower feeds it the recognizer's decision (is the action being performed) but its own
// match of the phase: the nearest kept example frame with velocities weighted more than the
// recognizer weighs them (PhaseFollowerSpec::velocity_weight), because with the recognizer's
// weights a hand going up and the same hand coming down match the same frames.
//
// Times are the example's clip (BVH) times, ActionModel::start_time + frame / frame_rate, as
// `tandem recognize run` reports them. docs/recognition.md has the measured tracking error.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tandem/anim/motion.h"
#include "tandem/core/error.h"
#include "tandem/recognition/features.h"
#include "tandem/recognition/recognizer.h"

namespace tandem::recognition {

struct ExampleClockOptions {
  double gain = 0.25;          // (0, 1]: share of the time error taken per feature frame
  double rate_gain = 0.02;     // [0, 1): share of the error per frame taken into the tempo
  double min_rate = 0.25;      // (0, max_rate]: slowest tempo followed [-]
  double max_rate = 3.0;       // fastest tempo followed [-]
  double gate = 0.4;           // [s] > 0: an estimate further from the prediction is far
  int relock_frames = 6;       // >= 1: far estimates in a row that move the clock to them
  double window = 0.4;         // [s] > 0: the estimate is the median of the matches this recent
  int min_votes = 3;           // >= 1: matches in the window needed to lock on
  double max_backward = 0.05;  // [s] >= 0: how far the clock may run back while locked on
  double coast = 0.5;          // [s] >= 0: after recognition stops, the last tempo holds this long
  double fallback_rate = 1.0;  // >= 0: the tempo when not following (1: the example's own)

  [[nodiscard]] bool Validate() const;
};

// The example time of one action, from per-frame recognitions.
class ExampleClock {
 public:
  // `action` is the followed action's index in the recognizer's model, `model` its ActionModel;
  // the clock starts at `start_time` [s] of the example (before any recognition it advances from
  // there by the fallback).
  ExampleClock(const ActionModel& model, int action, const ExampleClockOptions& options,
               double start_time);

  // One recognition at performance time t [s] (non-decreasing); returns the example time [s].
  double Update(const Recognition& r, double t);
  // [s] The example time at performance time t >= the last Update's, advanced at the current
  // tempo (for poses between feature frames).
  double TimeAt(double t) const;
  // [s] Where the clock expects the example to be at performance time t >= the last Update's,
  // while it is locked on (else unset): the time a match of the same part of the example is
  // near (PhaseFollower prefers matches there over lookalikes elsewhere in the example).
  std::optional<double> Predicted(double t) const;
  // Back to the start (a new performance).
  void Reset();

  const ExampleClockOptions& options() const { return options_; }

  double time() const { return time_; }  // [s] after the last Update
  double rate() const { return rate_; }  // [-] the tempo estimate
  // The clock is locked on and the action was recognized at the last Update.
  bool following() const { return following_; }
  bool locked() const { return locked_; }
  int action() const { return action_; }
  double first_time() const { return first_; }  // [s] of the action's first example frame
  double last_time() const { return last_; }    // [s] of its last

 private:
  double Lock(double matched);
  // [s] the example time dt [s] after the last Update while the action is not followed
  double Unfollowed(double dt) const;

  ExampleClockOptions options_;
  int action_ = 0;
  double first_ = 0, last_ = 0;  // [s] the action's part of the example
  double frame_rate_ = 30;       // [Hz] of example frames
  double start_time_ = 0;
  // state
  bool started_ = false;
  double t_ = 0;            // [s] performance time of the last Update
  double time_ = 0;         // [s] example time
  double rate_ = 1;         // [-]
  bool following_ = false;  // locked on and the action recognized at the last Update
  bool locked_ = false;     // the clock follows the matches
  std::vector<std::pair<double, double>> window_;  // ([s] performance time, [s] match)
  std::vector<double> scratch_;                    // the window carried forward
  double peak_ = 0;                                // [s] latest time reached since locking on
  int outliers_ = 0;                               // in a row
  double since_followed_ = 0;                      // [s] since recognition stopped
};

// The glue from a performer's poses to the example time: FeatureStream -> Recognizer ->
// ExampleClock, for one action of a trained model.
struct PhaseFollowerSpec {
  RecognizerModel model;  // as `tandem recognize train` writes it
  std::string action;     // the followed action's name in the model
  ExampleClockOptions clock;
  std::optional<double> floor = 0.0;  // [m] for FeatureStream (0: a performer placed in the world)
  // >= 0: the matched phase is the kept example frame nearest the performance frame over its
  // free effectors, with velocities weighted this much more than the recognizer weighs them
  // (0: the recognizer's own match, Recognition::example_frame). The recognizer weighs them
  // little (FeatureOptions::velocity_scale: a style changes speed more than path), so raising
  // a hand and lowering it match the same frames; to tell the phase, the direction of motion
  // matters. 5: a velocity scale of 0.1 s.
  double velocity_weight = 5;
  // >= 1: a repeating example (each swing of a wave) has a lookalike frame in every cycle, and
  // the nearest frame jumps between them. So while the clock is locked on, the match is the
  // nearest frame within the clock's gate of its prediction unless the nearest anywhere is more
  // than this many times nearer (the performer is elsewhere: it then counts as a far estimate);
  // before it locks on, the earliest local minimum along the example within this share of the
  // nearest (a performance starts at the example's first cycle, not at a later one).
  // 1: the nearest frame anywhere, always.
  double lookalike_share = 3;
  // [s] the example (clip) time reported as 0: an LS example is the part of the clip that
  // starts there, on its own clock
  double clock_origin = 0;
};

class PhaseFollower {
 public:
  // Fails, naming `source`, if the action is not in the model (the error lists the model's),
  // the model is not a valid recognizer, or the skeleton lacks the effectors features need.
  static Result<PhaseFollower> Create(const PhaseFollowerSpec& spec, const anim::Skeleton& skeleton,
                                      const anim::Pose& reference, std::string_view source);

  // A performer pose at time t [s] (non-decreasing): the example time [s] for it, relative to
  // clock_origin. Feature frames that became due go through the recognizer and the clock.
  double Push(const anim::Pose& pose, double t);
  // A new performance: features, recognizer and clock start over.
  void Reset();

  const ExampleClock& clock() const { return clock_; }
  const std::string& action() const { return action_.name; }  // the followed action
  const Recognition& last_recognition() const { return last_; }
  double clock_origin() const { return origin_; }

 private:
  PhaseFollower(FeatureStream stream, Recognizer recognizer, ActionModel action,
                double velocity_weight, double lookalike_share, ExampleClock clock, double origin)
      : stream_(std::move(stream)),
        recognizer_(std::move(recognizer)),
        action_(std::move(action)),
        velocity_weight_(velocity_weight),
        lookalike_share_(lookalike_share),
        clock_(clock),
        origin_(origin) {}

  // the kept example frame matched to a performance frame (see lookalike_share)
  int Match(const FeatureFrame& frame);

  FeatureStream stream_;
  Recognizer recognizer_;
  ActionModel action_;  // the followed action
  double velocity_weight_ = 5;
  double lookalike_share_ = 1.5;
  ExampleClock clock_;
  double origin_ = 0;
  Recognition last_;
  std::vector<double> distances_;  // scratch: (kept example frames) to the performance frame
};

}  // namespace tandem::recognition
