#include "tandem/server/replay.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "tandem/io/file.h"
#include "tandem/physics/world.h"
#include "tandem/server/state_json.h"

namespace tandem::server {
namespace {

// every "</" of inlined text as "<\/", so no string in it can end the <script> element
std::string ScriptSafe(std::string_view text) {
  std::string out;
  out.reserve(text.size() + 64);
  for (std::size_t i = 0; i < text.size(); ++i) {
    out += text[i];
    if (text[i] == '<' && i + 1 < text.size() && text[i + 1] == '/') out += '\\';
  }
  return out;
}

}  // namespace

ReplayRecorder::ReplayRecorder(const control::Simulation& sim, double frame_rate)
    : scene_(SceneJson(sim.spec())), frame_rate_(frame_rate) {}

void ReplayRecorder::Record(const control::Simulation& sim,
                            std::span<const control::SimulationEvent> events,
                            std::span<const LsView* const> ls) {
  const control::SimulationSpec& spec = sim.spec();
  std::vector<physics::CharacterState> states;
  std::vector<physics::KinematicState> targets;
  std::vector<CharacterFrame> frames;
  for (int c = 0; c < sim.num_characters(); ++c) {
    const control::CharacterSetup& setup = spec.characters[c];
    states.push_back(sim.world().GetCharacterState(c));
    // a supervised character's target is its active controller's, not its own motion's
    targets.push_back(
        sim.controller_name(c).empty()
            ? physics::SampleKinematicState(setup.body, setup.motion, sim.MotionTime(c, sim.time()))
            : sim.target(c));
  }
  for (int c = 0; c < sim.num_characters(); ++c) {
    const control::CharacterSetup& setup = spec.characters[c];
    frames.push_back(CharacterFrame{.name = setup.name,
                                    .body = &setup.body,
                                    .bodies_w = states[c].bodies.bodies_w,
                                    .target_w = targets[c].bodies_w,
                                    .y = sim.metrics(c).y,
                                    .error = sim.metrics(c).tracking_error_mean,
                                    .ls = c < static_cast<int>(ls.size()) ? ls[c] : nullptr,
                                    .controller = sim.controller_name(c),
                                    .dynamic = sim.dynamic(c)});
  }
  std::vector<Transform> objects;
  for (std::size_t o = 0; o < spec.objects.size(); ++o) {
    objects.push_back(sim.world().ObjectPose(static_cast<int>(o)));
  }
  std::vector<LiveEvent> live_events;
  for (const control::SimulationEvent& e : events) {
    live_events.push_back(ToLiveEvent(e));
  }
  frames_.push_back(
      StateJson(sim.time(), 1.0, false, frames_.size(), frames, objects, live_events));
}

Result<std::string> ReplayRecorder::Html(const std::filesystem::path& viewer_dir) const {
  auto page = io::ReadFile(viewer_dir / "index.html", 1 << 20);
  if (!page) return page.error();
  auto script = io::ReadFile(viewer_dir / "viewer.js", 64 << 20);
  if (!script) return script.error();
  constexpr std::string_view kData = "<!--TANDEM_DATA-->";
  constexpr std::string_view kScript = "<script src=\"viewer.js\"></script>";
  const auto data_at = page->find(kData);
  const auto script_at = page->find(kScript);
  if (data_at == std::string::npos || script_at == std::string::npos || script_at < data_at) {
    return Error{"cannot write the replay", (viewer_dir / "index.html").string(),
                 "not the viewer's page (no data and script placeholders)"};
  }
  std::string data = fmt::format("{{\"rate\":{},\"scene\":{},\"frames\":[", frame_rate_, scene_);
  for (std::size_t f = 0; f < frames_.size(); ++f) {
    if (f) data += ',';
    data += frames_[f];
  }
  data += "]}";
  std::string html;
  html.reserve(page->size() + data.size() + script->size() + 128);
  html.append(*page, 0, data_at);
  html += "<script>window.TANDEM_REPLAY = ";
  html += ScriptSafe(data);
  html += ";</script>";
  html.append(*page, data_at + kData.size(), script_at - data_at - kData.size());
  html += "<script>";
  html += ScriptSafe(*script);
  html += "</script>";
  html.append(*page, script_at + kScript.size());
  return html;
}

}  // namespace tandem::server
