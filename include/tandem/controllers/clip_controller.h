// Kinematic clip controllers (second paper, §2.3) and their dynamic tracking controllers
// (§2.6.1).
//
// A ClipController holds one or more clips on its character's skeleton. It bids for the
// character when the character's state matches one of its frames by Eq. 1 under its threshold,
// the best frame being where it enters; its playback is placed where the character stands and
// turned the way it faces (Eq. 1 leaves global translation and heading out, so the clip must be
// put there). It does not bid for a simulated character that is falling. While it plays, the
// ground is passive to the character (a kinematic body touches the floor only where the clip puts
// it: the clip's implicit constraint); a touch by anything active ends kinematic
// control unless the struck state still matches the clip within `contact_threshold` (a
// secondary motion: the character pushes the other and is not pushed back).
//
// Its TrackingController follows through: from the switch on, the KD controller follows the same
// clip from the same time and placement, so an impact adjusts the motion instead of stopping it.
// It fails when the character is falling (controllers/balance.h) or down, and succeeds once the
// character has followed the clip closely for a while untouched; then a kinematic controller may
// take it back.
//
// Usage:
//   auto clips = ClipLibrary::Create(body, {walk}, options);        // Result<shared_ptr<...>>
//   auto walk = std::make_unique<ClipController>("walk", *clips, spec);
//   auto follow = std::make_unique<TrackingController>("walk.tracking", *clips, tracking_spec);
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tandem/anim/motion.h"
#include "tandem/anim/pose_index.h"
#include "tandem/controllers/controller.h"
#include "tandem/controllers/pose_features.h"
#include "tandem/core/error.h"

namespace tandem::controllers {

// Clips with their Eq. 1 features precomputed at every frame and indexed for the nearest-frame
// search (anim/pose_index.h).
struct ClipLibrary {
  struct Options {
    bool loop = false;  // a clip plays over and over, each cycle carried on (anim/loop.h)
    SimilarityWeights weights = DefaultSimilarityWeights();
  };

  // Clips of `body`'s skeleton, on their floor (control::PlaceMotion). Fails on an empty list, a
  // clip of another skeleton or without frames.
  static Result<std::shared_ptr<const ClipLibrary>> Create(const anim::BodyModel& body,
                                                           std::vector<anim::Motion> clips,
                                                           const Options& options);

  const anim::BodyModel* body = nullptr;
  std::vector<anim::Motion> clips;
  std::vector<Transform> loop_displacements;  // (nclips) one cycle's (identity unlooped)
  std::vector<int> first_frames;              // (nclips + 1) the clips' frames in the index
  std::vector<double> weights;                // (nbodies * 6) Eq. 1's per dimension
  std::optional<anim::PoseIndex> index;       // set by Create
  bool loop = false;

  // [s] clip c's length
  double duration(int c) const { return clips[c].duration(); }
  // The index's frame of clip `clip` nearest to `clip_time` [s].
  int Frame(int clip, double clip_time) const;
  // Where a bid enters: the bid's frame placed where the character of `view` stands, facing the
  // way it faces (AlignClip).
  Handover Entry(const Bid& bid, const CharacterView& view) const;
};

// One clip playing from a time, placed in the world: what a clip controller and its tracking
// controller both play.
class ClipPlayback {
 public:
  void Start(const ClipLibrary& library, const Handover& from);
  // The target at simulation time `time`, placed (and carried over loop cycles).
  void Sample(const ClipLibrary& library, double time, physics::KinematicState& out);
  // Where the playback is at `time`, for a controller that follows through.
  Handover At(const ClipLibrary& library, double time) const;
  // [s] into the clip at `time`, not wrapped; past its duration an unlooped clip has ended.
  double ClipTime(double time) const { return from_.clip_time + (time - from_.time); }
  int clip() const { return from_.clip; }

 private:
  Handover from_;
  physics::KinematicTrack track_;
};

struct ClipControllerSpec {
  double threshold = 0.2;  // [rad] Eq. 1: bids when the best frame's s is at most this
  // [rad] a touch leaving s of the struck state to the playing frame at most this keeps the
  // character kinematic (0: every touch by an active object switches; large: never)
  double contact_threshold = 0;
  std::vector<std::string> passive;  // objects and characters passive while it plays
};

class ClipController final : public Controller {
 public:
  ClipController(std::string name, std::shared_ptr<const ClipLibrary> library,
                 ClipControllerSpec spec);

  const std::string& name() const override { return name_; }
  ControlMode mode() const override { return ControlMode::kKinematic; }
  std::optional<Bid> CanActivate(const CharacterView& view) const override;
  void Activate(const CharacterView& view, const Bid& bid) override;
  void Activate(const CharacterView& view, const Handover& from) override;
  void Target(const CharacterView& view, physics::KinematicState& out) override;
  ControllerStatus Status(const CharacterView& view) const override;
  std::optional<Handover> Playing(double time) const override;
  bool GroundIsPassive(int body, const physics::KinematicState& target) const override;
  bool Absorbs(const CharacterView& view) const override;
  std::span<const std::string> passive() const override { return spec_.passive; }

  const ClipLibrary& library() const { return *library_; }
  const ClipControllerSpec& spec() const { return spec_; }

 private:
  std::string name_;
  std::shared_ptr<const ClipLibrary> library_;
  ClipControllerSpec spec_;
  ClipPlayback playback_;
};

struct TrackingSpec {
  control::KdParams kd;  // the KD controller that follows the clip (y < 1: the support rule)
  // succeeded once the character has stayed within settle_error [m] (mean body error) of the clip,
  // untouched by active objects, for settle_time [s]
  double settle_time = 1.0;
  double settle_error = 0.05;
};

// How a tracking controller's follow-through ends (§2.6.1), whatever it follows: it fails when
// the character is falling or down, and succeeds once the character has followed within
// settle_error, untouched, for settle_time. Start at activation, Update at every target.
class Settling {
 public:
  void Start(double time) {
    since_ = time;
    settled_ = false;
  }
  void Update(const CharacterView& view, const TrackingSpec& spec);
  ControllerStatus Status(const CharacterView& view) const;

 private:
  double since_ = 0;  // [s] simulation time since which it has followed closely
  bool settled_ = false;
};

class TrackingController final : public Controller {
 public:
  TrackingController(std::string name, std::shared_ptr<const ClipLibrary> library,
                     TrackingSpec spec);

  const std::string& name() const override { return name_; }
  ControlMode mode() const override { return ControlMode::kDynamic; }
  // Only takes over from its kinematic controller (Activate with a Handover): no bid.
  std::optional<Bid> CanActivate(const CharacterView&) const override { return std::nullopt; }
  void Activate(const CharacterView& view, const Bid& bid) override;
  void Activate(const CharacterView& view, const Handover& from) override;
  void Target(const CharacterView& view, physics::KinematicState& out) override;
  ControllerStatus Status(const CharacterView& view) const override;
  std::optional<Handover> Playing(double time) const override;
  const control::KdParams* kd() const override { return &spec_.kd; }

 private:
  std::string name_;
  std::shared_ptr<const ClipLibrary> library_;
  TrackingSpec spec_;
  ClipPlayback playback_;
  Settling settling_;
};

// The placement that puts a clip's frame where a character is: the clip's pelvis heading frame
// (anim/heading.h) onto the character's, its height kept (the clip stands on its floor).
Transform AlignClip(const Transform& clip_pelvis_w, const Transform& character_pelvis_w);

}  // namespace tandem::controllers
