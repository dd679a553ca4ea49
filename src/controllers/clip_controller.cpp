#include "tandem/controllers/clip_controller.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "tandem/anim/heading.h"
#include "tandem/anim/loop.h"
#include "tandem/core/assert.h"

namespace tandem::controllers {

Transform AlignClip(const Transform& clip_pelvis_w, const Transform& character_pelvis_w) {
  return anim::HeadingFrame(character_pelvis_w) * anim::HeadingFrame(clip_pelvis_w).Inverse();
}

Result<std::shared_ptr<const ClipLibrary>> ClipLibrary::Create(const anim::BodyModel& body,
                                                               std::vector<anim::Motion> clips,
                                                               const Options& options) {
  if (clips.empty()) return Error{"cannot build the clip library", "clips", "no clips"};
  auto lib = std::make_shared<ClipLibrary>();
  lib->body = &body;
  lib->loop = options.loop;
  lib->weights = FeatureWeights(body, options.weights);
  const int dims = FeatureSize(body);
  const int pelvis = body.bodies[0].joint;
  std::vector<double> features;
  lib->first_frames.push_back(0);
  for (std::size_t c = 0; c < clips.size(); ++c) {
    anim::Motion& clip = clips[c];
    const std::string where = fmt::format("clip {}", c + 1);
    if (clip.num_frames < 2) {
      return Error{"cannot build the clip library", where, "a clip needs two frames or more"};
    }
    if (pelvis < 0 || pelvis >= clip.num_joints() ||
        static_cast<int>(body.joint_to_body.size()) != clip.num_joints()) {
      return Error{"cannot build the clip library", where,
                   "the clip is not of the character's skeleton"};
    }
    lib->loop_displacements.push_back(options.loop ? anim::MakeLoopable(clip, pelvis)
                                                   : Transform::Identity());
    physics::KinematicTrack track;
    physics::KinematicState state;
    for (int f = 0; f < clip.num_frames; ++f) {
      track.Sample(body, clip, f / clip.frame_rate, state);
      const std::size_t at = features.size();
      features.resize(at + dims);
      PoseFeatures(body, state, std::span<double>(features).subspan(at, dims));
    }
    lib->first_frames.push_back(lib->first_frames.back() + clip.num_frames);
  }
  lib->clips = std::move(clips);
  auto index = anim::PoseIndex::Build(features, dims, lib->weights);
  if (!index) return index.error();
  lib->index.emplace(std::move(*index));
  return std::shared_ptr<const ClipLibrary>(std::move(lib));
}

int ClipLibrary::Frame(int clip, double clip_time) const {
  const int frame = static_cast<int>(std::lround(clip_time * clips[clip].frame_rate));
  return first_frames[clip] + std::clamp(frame, 0, clips[clip].num_frames - 1);
}

Handover ClipLibrary::Entry(const Bid& bid, const CharacterView& view) const {
  const anim::Motion& clip = clips[bid.clip];
  const double clip_time = bid.frame / clip.frame_rate;
  physics::KinematicTrack track;
  physics::KinematicState entry;
  track.Sample(*body, clip, clip_time, entry);
  return {.clip = bid.clip,
          .clip_time = clip_time,
          .placement = AlignClip(entry.bodies_w[0], view.state->bodies.bodies_w[0]),
          .time = view.time};
}

void ClipPlayback::Start(const ClipLibrary& library, const Handover& from) {
  (void)library;  // for the assert
  TANDEM_ASSERT(from.clip >= 0 && from.clip < static_cast<int>(library.clips.size()),
                "a clip of the library");
  from_ = from;
  track_ = physics::KinematicTrack{};
}

void ClipPlayback::Sample(const ClipLibrary& library, double time, physics::KinematicState& out) {
  const Handover at = At(library, time);
  const double duration = library.duration(from_.clip);
  track_.Sample(*library.body, library.clips[from_.clip], at.clip_time, out);
  physics::MoveKinematicState(at.placement, out);
  if (!library.loop && ClipTime(time) >= duration) physics::StopKinematicState(out);
}

Handover ClipPlayback::At(const ClipLibrary& library, double time) const {
  Handover at = from_;
  at.time = time;
  const double duration = library.duration(from_.clip);
  double t = ClipTime(time);
  if (library.loop && duration > 0) {
    const int cycles = static_cast<int>(std::floor(t / duration));
    at.placement =
        from_.placement *
        anim::RepeatDisplacement(library.loop_displacements[from_.clip], std::max(cycles, 0));
    t -= std::max(cycles, 0) * duration;
  }
  at.clip_time = std::clamp(t, 0.0, duration);
  return at;
}

ClipController::ClipController(std::string name, std::shared_ptr<const ClipLibrary> library,
                               ClipControllerSpec spec)
    : name_(std::move(name)), library_(std::move(library)), spec_(std::move(spec)) {
  TANDEM_ASSERT(library_ && library_->index, "a clip library");
}

std::optional<Bid> ClipController::CanActivate(const CharacterView& view) const {
  // a clip on its floor cannot catch a simulated character that is falling
  if (view.dynamic && view.balance.falling) return std::nullopt;
  const anim::PoseIndex::Match m = library_->index->Nearest(view.features);
  if (m.frame < 0 || !(m.similarity <= spec_.threshold)) return std::nullopt;
  const auto& first = library_->first_frames;
  const int clip =
      static_cast<int>(std::upper_bound(first.begin(), first.end(), m.frame) - first.begin()) - 1;
  return Bid{.score = m.similarity, .clip = clip, .frame = m.frame - first[clip]};
}

void ClipController::Activate(const CharacterView& view, const Bid& bid) {
  playback_.Start(*library_, library_->Entry(bid, view));
}

void ClipController::Activate(const CharacterView& view, const Handover& from) {
  Handover h = from;
  h.time = view.time;
  playback_.Start(*library_, h);
}

void ClipController::Target(const CharacterView& view, physics::KinematicState& out) {
  playback_.Sample(*library_, view.time, out);
}

ControllerStatus ClipController::Status(const CharacterView& view) const {
  const bool ended =
      !library_->loop && playback_.ClipTime(view.time) >= library_->duration(playback_.clip());
  return ended ? ControllerStatus::kSucceeded : ControllerStatus::kNominal;
}

std::optional<Handover> ClipController::Playing(double time) const {
  return playback_.At(*library_, time);
}

bool ClipController::GroundIsPassive(int, const physics::KinematicState&) const {
  // a kinematic body touches the floor only where its clip puts it: the clip's own floor
  // contact (feet in a stride, hands and knees in a get-up), however retargeting or the model's
  // hinges moved the played body from the clip's
  return true;
}

bool ClipController::Absorbs(const CharacterView& view) const {
  const Handover at = playback_.At(*library_, view.time);
  return library_->index->Similarity(view.features, library_->Frame(at.clip, at.clip_time)) <=
         spec_.contact_threshold;
}

TrackingController::TrackingController(std::string name, std::shared_ptr<const ClipLibrary> library,
                                       TrackingSpec spec)
    : name_(std::move(name)), library_(std::move(library)), spec_(std::move(spec)) {
  TANDEM_ASSERT(library_ != nullptr, "a clip library");
}

void TrackingController::Activate(const CharacterView& view, const Bid& bid) {
  Activate(view, library_->Entry(bid, view));
}

void TrackingController::Activate(const CharacterView& view, const Handover& from) {
  Handover h = from;
  h.time = view.time;
  playback_.Start(*library_, h);
  settling_.Start(view.time);
}

void TrackingController::Target(const CharacterView& view, physics::KinematicState& out) {
  playback_.Sample(*library_, view.time, out);
  settling_.Update(view, spec_);
}

ControllerStatus TrackingController::Status(const CharacterView& view) const {
  return settling_.Status(view);
}

void Settling::Update(const CharacterView& view, const TrackingSpec& spec) {
  const bool close = !view.touched && view.tracking_error <= spec.settle_error;
  if (!close) since_ = view.time;
  settled_ = close && view.time - since_ >= spec.settle_time;
}

ControllerStatus Settling::Status(const CharacterView& view) const {
  // falling or down: the motion cannot be followed, a protective controller may take over
  if (view.fallen || view.balance.falling) return ControllerStatus::kFailed;
  return settled_ ? ControllerStatus::kSucceeded : ControllerStatus::kNominal;
}

std::optional<Handover> TrackingController::Playing(double time) const {
  return playback_.At(*library_, time);
}

}  // namespace tandem::controllers
