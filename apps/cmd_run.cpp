// tandem run SCENE.toml -o OUTDIR [--motion CLIP.bvh] [--duration S] [--json]
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <vector>

#include "commands.h"
#include "tandem/anim/kinematics.h"
#include "tandem/control/ls_stream.h"
#include "tandem/control/simulation.h"
#include "tandem/io/bvh.h"
#include "tandem/io/file.h"
#include "tandem/io/gltf.h"
#include "tandem/io/scene.h"
#include "tandem/runtime/scene_setup.h"
#ifdef TANDEM_WITH_SERVER
#include "tandem/server/replay.h"
#endif

namespace tandem::apps {
namespace {

struct RunArgs {
  std::string scene;
  std::string output;
  std::string motion;  // replaces the first character's motion
  double duration = 0;
  bool json = false;
  bool quiet = false;
};

struct Recorded {
  anim::Motion simulated;  // on the character's own skeleton
  double file_scale = 1;   // [m per BVH unit] of the source, for the written BVH
  double error_sum = 0;    // of per-step mean errors, for the mean over time
  double error_max = 0;
  long steps = 0;
  int divergences = 0;
  int falls = 0;
  double ls_simulated_error_max = 0;  // [m] simulated effectors to their LS repair targets
  // per grip: [m] largest and summed distance from its target while holding, steps held
  std::vector<double> grip_error_max, grip_error_sum;
  std::vector<long> grip_steps;
  double initial_kinetic_energy = 0;         // [J] simulated, at t = 0
  double initial_target_kinetic_energy = 0;  // [J] the target's (the capture's motion) at t = 0
};

// What a run did to hold a character up and how its feet met the floor (docs/cli.md):
// what the capture preparation changed, the residual support (control::CharacterTotals), the
// feet in the capture's stance.
nlohmann::json HonestySummary(const control::Simulation& sim, int c, const Recorded& r) {
  const control::CharacterSetup& setup = sim.spec().characters[c];
  const control::CharacterTotals& t = sim.totals(c);
  const control::CapturePreparation& p = setup.preparation;
  const double weight = setup.body.total_mass * sim.spec().gravity.norm();
  nlohmann::json feet = nlohmann::json::object();
  for (int side = 0; side < 2; ++side) {
    const long stance = t.target_stance_steps[side];
    feet[side == 0 ? "left" : "right"] = {
        {"capture_stance_s", stance * sim.spec().timestep},
        {"contact_fraction",
         stance > 0 ? static_cast<double>(t.stance_contact_steps[side]) / stance : 0.0},
        {"touch_fraction",
         stance > 0 ? static_cast<double>(t.stance_touch_steps[side]) / stance : 0.0},
        {"within_1cm_fraction",
         stance > 0 ? static_cast<double>(t.stance_close_steps[side]) / stance : 0.0},
        {"stance_height_mean_m", stance > 0 ? t.stance_height_sum[side] / stance : 0.0},
        {"stance_height_max_m", t.stance_height_max[side]}};
  }
  return {{"leading_frames_skipped", p.leading_frames},
          {"leading_time_s", p.leading_time},
          {"floor",
           {{"tilt_deg", p.floor.tilt * 180.0 / kPi},
            {"height_m", p.floor.height},
            {"stance_spread_m", p.floor.spread},
            {"planted_max_m", p.planting.max_correction},
            {"swing_lift_max_m", p.planting.max_swing_lift}}},
          {"feet", feet},
          {"body_weight_n", weight},
          {"residual_impulse_ns", t.residual_impulse},
          {"residual_force_max_n", t.residual_force_max},
          {"residual_share", t.time > 0 ? t.residual_impulse / (weight * t.time) : 0.0},
          {"grip_impulse_ns", t.grip_impulse},
          {"unsupported_s", t.unsupported_time},
          {"longest_unsupported_s", t.longest_unsupported},
          {"released_s", t.released_time},
          {"motion_end_s",
           t.motion_end_time >= 0 ? nlohmann::json(t.motion_end_time) : nlohmann::json(nullptr)},
          {"initial_kinetic_energy_j", r.initial_kinetic_energy},
          {"capture_kinetic_energy_j", r.initial_target_kinetic_energy}};
}

// What an LS character's policy did over its motion (docs/ls-control.md): the repair targets'
// distances before and after repair, and x per body (at the body's joint): mean, min and max.
// With a recognizer, `followed` (per frame: the clock followed the performance) is not empty, and
// the summary says what drove q_exp's time and where it was at each frame. `frames` are the
// frames composed: all of the motion's, or a dynamic character's up to where the run reached
// (composed in the simulation loop), `followed` those frames' first.
nlohmann::json LsSummary(const control::CharacterSetup& setup,
                         std::span<const control::LsFrame> frames,
                         std::span<const std::uint8_t> followed) {
  followed = followed.first(std::min(followed.size(), frames.size()));
  double before = 0, after = 0;
  long constrained = 0;
  for (const control::LsFrame& f : frames) {
    if (f.targets.empty()) continue;
    ++constrained;
    before = std::max(before, f.error_before);
    after = std::max(after, f.error_after);
  }
  nlohmann::json x = nlohmann::json::object();
  for (const anim::Body& b : setup.body.bodies) {
    double sum = 0, lo = 1, hi = 0;
    for (const control::LsFrame& f : frames) {
      sum += f.x[b.joint];
      lo = std::min(lo, f.x[b.joint]);
      hi = std::max(hi, f.x[b.joint]);
    }
    x[b.name] = {{"mean", frames.empty() ? 0.0 : sum / frames.size()}, {"min", lo}, {"max", hi}};
  }
  nlohmann::json out = {{"frames", frames.size()},
                        {"constrained_frames", constrained},
                        {"constraint_error_before_max_m", before},
                        {"constraint_error_max_m", after},
                        {"x", x},
                        {"example_clock", followed.empty() ? "example" : "recognizer"}};
  if (!followed.empty()) {
    // [s] q_exp's time per frame of the character's motion (0 at the example part's start)
    nlohmann::json times = nlohmann::json::array();
    for (const control::LsFrame& f : frames)
      times.push_back(std::round(f.example_time * 1e4) / 1e4);
    out["example_times"] = std::move(times);
    // per frame, 1: the clock followed the recognized action
    out["followed"] = std::vector<std::uint8_t>(followed.begin(), followed.end());
    out["followed_frames"] = std::count(followed.begin(), followed.end(), 1);
  }
  return out;
}

int RunScene(const RunArgs& args) {
  const auto wall_start = std::chrono::steady_clock::now();
  auto scene = io::ReadScene(args.scene);
  if (!scene) return Fail(scene.error().message());
  if (!args.motion.empty()) scene->characters[0].motion = std::filesystem::absolute(args.motion);
  if (args.duration > 0) scene->duration = args.duration;

  // characters, objects and launches (runtime/scene_setup.h, shared with tandem serve)
  auto built = runtime::BuildSimulationSpec(*scene);
  if (!built) return Fail(built.error().message());
  control::SimulationSpec spec = std::move(built->spec);
  const std::vector<std::vector<control::LsFrame>> ls_frames = std::move(built->ls_frames);
  const std::vector<std::vector<std::uint8_t>> ls_followed = std::move(built->ls_followed);
  std::vector<Recorded> recorded;
  for (std::size_t c = 0; c < spec.characters.size(); ++c) {
    Recorded r;
    r.simulated.skeleton = spec.characters[c].motion.skeleton;
    r.simulated.frame_rate = scene->output_rate;
    r.file_scale = built->file_scales[c];
    const std::size_t grips = spec.characters[c].grips.size();
    r.grip_error_max.assign(grips, 0.0);
    r.grip_error_sum.assign(grips, 0.0);
    r.grip_steps.assign(grips, 0);
    recorded.push_back(std::move(r));
  }

  auto sim = control::Simulation::Create(std::move(spec));
  if (!sim) return Fail(sim.error().message());
  // supervised characters switch controllers inside every step (supervisor/supervisor.h)
  auto supervisors = runtime::AddSupervisors(built->supervisors, *sim);
  if (!supervisors) return Fail(supervisors.error().message());
  // a dynamic LS character's frames are composed as the simulation reaches them, with what the
  // simulated body touches (control/ls_stream.h: landed feet are constrained for the character;
  // scene setup composed only the first ones, for the start state); a kinematic character's
  // touches change nothing, so it keeps the motion composed before simulating
  std::vector<std::optional<control::LsStream>> streams(sim->num_characters());
  for (int c = 0; c < sim->num_characters(); ++c) {
    const control::CharacterSetup& setup = sim->spec().characters[c];
    if (!control::ComposedInLoop(setup)) continue;
    auto stream = control::LsStream::Create(*sim, c, std::move(built->ls_performers[c]),
                                            std::move(built->ls_example_times[c]));
    if (!stream) return Fail(stream.error().message());
    streams[c].emplace(std::move(*stream));
    streams[c]->ComposeAhead(*sim, sim->time());  // the frames the first output frame shows
  }
  // what each LS character's policy did, per frame of its motion (empty without a policy)
  const auto ls_frames_of = [&](int c) -> std::span<const control::LsFrame> {
    if (streams[c]) return streams[c]->frames();
    return ls_frames[c];
  };

  std::error_code ec;
  std::filesystem::create_directories(args.output, ec);
  if (ec)
    return Fail(fmt::format("{}: cannot create the output folder: {}", args.output, ec.message()));

  // metrics.csv header
  std::string csv = "time_s";
  for (int c = 0; c < sim->num_characters(); ++c) {
    const std::string& n = sim->spec().characters[c].name;
    csv += fmt::format(
        ",{0}.tracking_error_mean_m,{0}.tracking_error_max_m,{0}.root_height_m,"
        "{0}.contacts,{0}.kinetic_energy_j,{0}.supported,{0}.residual_force_n,"
        "{0}.residual_torque_nm",
        n);
    // per foot: the simulated foot on the ground, its lowest point, the capture's foot on its
    // floor (the target's, within control::kFootContactHeight)
    for (const char* foot : {"foot_l", "foot_r"}) {
      csv += fmt::format(",{0}.{1}.contact,{0}.{1}.touch,{0}.{1}.height_m,{0}.{1}.capture_contact",
                         n, foot);
    }
    for (const anim::Body& b : sim->spec().characters[c].body.bodies) {
      csv += fmt::format(",{}.y.{}", n, b.name);
    }
    for (const anim::Body& b : sim->spec().characters[c].body.bodies) {
      csv += fmt::format(",{}.error_m.{}", n, b.name);
    }
    for (std::size_t g = 0; g < sim->spec().characters[c].grips.size(); ++g) {
      csv += fmt::format(",{}.grip_distance_m.{}", n, g);
    }
    if ((*supervisors)[c]) csv += fmt::format(",{0}.controller,{0}.dynamic", n);
    // an LS character: x per body (at the body's joint) and the effectors it touches with
    const control::CharacterSetup& setup = sim->spec().characters[c];
    if (setup.ls) {
      for (const anim::Body& b : setup.body.bodies) csv += fmt::format(",{}.x.{}", n, b.name);
      for (anim::Segment e : setup.ls->effectors) {
        csv += fmt::format(",{}.touching.{}", n, anim::SegmentName(e));
      }
    }
  }
  csv += "\n";
  std::string events_jsonl;
#ifdef TANDEM_WITH_SERVER
  server::ReplayRecorder replay(*sim, scene->output_rate);  // replay.html
#endif
  std::vector<control::SimulationEvent> frame_events;  // since the last recorded frame
  auto record_events = [&] {
    for (const control::SimulationEvent& e : sim->TakeEvents()) {
      frame_events.push_back(e);
      nlohmann::json j{{"time_s", e.time},
                       {"kind", control::EventKindName(e.kind)},
                       {"who", e.character},
                       {"detail", e.detail}};
      for (const control::EventField& f : e.fields) {
        std::visit([&](const auto& v) { j[f.key] = v; }, f.value);
      }
      events_jsonl += j.dump() + "\n";
      for (int c = 0; c < sim->num_characters(); ++c) {
        if (sim->spec().characters[c].name != e.character) continue;
        recorded[c].divergences += e.kind == control::EventKind::kDivergence;
        recorded[c].falls += e.kind == control::EventKind::kFall;
      }
    }
  };
  // what the replay's viewer says of each LS character (server::LsView): x per body, q_exp's time,
  // the example's action and whether the recognizer follows the performer
  std::vector<std::string> ls_actions(sim->num_characters());
  for (int c = 0; c < sim->num_characters(); ++c) {
    if (!scene->characters[c].ls) continue;
    const io::SceneLs& l = *scene->characters[c].ls;
    ls_actions[c] = built->ls_follow[c] ? built->ls_follow[c]->action
                    : !l.action.empty() ? l.action
                    : l.example         ? l.example->stem().string()
                                        : std::string();
  }
  std::vector<std::vector<double>> ls_body_x(sim->num_characters());
#ifdef TANDEM_WITH_SERVER
  std::vector<server::LsView> ls_views(sim->num_characters());
  std::vector<const server::LsView*> ls_view_of(sim->num_characters(), nullptr);
#endif
  auto record_frame = [&] {
    csv += fmt::format("{:.4f}", sim->time());
    for (int c = 0; c < sim->num_characters(); ++c) {
      const control::CharacterMetrics& m = sim->metrics(c);
      csv +=
          fmt::format(",{:.5f},{:.5f},{:.4f},{},{:.3f},{:d},{:.2f},{:.2f}", m.tracking_error_mean,
                      m.tracking_error_max, m.root_height, m.contacts, m.kinetic_energy,
                      m.supported, m.residual_force.norm(), m.residual_torque.norm());
      for (int side = 0; side < 2; ++side) {
        csv += fmt::format(",{:d},{:d},{:.4f},{:d}", m.foot_contact[side], m.foot_touch[side],
                           m.foot_height[side], m.target_foot_contact[side]);
      }
      for (double y : m.y) csv += fmt::format(",{:.4f}", y);
      for (double e : m.body_errors) csv += fmt::format(",{:.5f}", e);
      for (double d : m.grip_distances) csv += fmt::format(",{:.5f}", d);
      if (const supervisor::Supervisor* sup = (*supervisors)[c]) {
        csv += fmt::format(",{},{:d}", sup->active().name(), sim->dynamic(c));
      }
      const anim::Pose simulated = sim->SimulatedPose(c);
      recorded[c].simulated.AppendFrame(simulated);
      // an LS character: how far the simulated effectors are from the repair's targets
      const std::span<const control::LsFrame> lf = ls_frames_of(c);
      if (!lf.empty()) {
        const control::CharacterSetup& setup = sim->spec().characters[c];
        const double t = sim->MotionTime(c, sim->time());
        const auto k = std::clamp<long>(std::lround(t * setup.motion.frame_rate), 0,
                                        static_cast<long>(lf.size()) - 1);
        ls_body_x[c].clear();
        for (const anim::Body& b : setup.body.bodies) {
          ls_body_x[c].push_back(lf[k].x[b.joint]);
          csv += fmt::format(",{:.4f}", lf[k].x[b.joint]);
        }
#ifdef TANDEM_WITH_SERVER
        ls_views[c] =
            server::LsView{.x = ls_body_x[c],
                           .example_time = lf[k].example_time,
                           .action = ls_actions[c],
                           .following = ls_followed[c].empty() ? -1 : int{ls_followed[c][k] != 0}};
        ls_view_of[c] = &ls_views[c];
#endif
        for (std::size_t e = 0; e < setup.ls->effectors.size(); ++e) {
          csv += fmt::format(",{}", e < lf[k].touching.size() ? int{lf[k].touching[e]} : 0);
        }
        if (!lf[k].targets.empty()) {
          const auto world = anim::ForwardKinematics(setup.motion.skeleton, simulated);
          for (const anim::IkTarget& target : lf[k].targets) {
            recorded[c].ls_simulated_error_max =
                std::max(recorded[c].ls_simulated_error_max,
                         (world[target.joint].translation - target.position_w).norm());
          }
        }
      }
    }
    csv += "\n";
#ifdef TANDEM_WITH_SERVER
    replay.Record(*sim, frame_events, ls_view_of);
#endif
    frame_events.clear();
  };

  const long steps = std::lround(scene->duration / scene->timestep);
  const double frame_interval = 1.0 / scene->output_rate;
  double next_frame = 0;
  const bool progress = !args.quiet && !args.json && ::isatty(STDERR_FILENO);
  int last_percent = -1;
  for (int c = 0; c < sim->num_characters(); ++c) {
    recorded[c].initial_kinetic_energy = sim->metrics(c).kinetic_energy;
    recorded[c].initial_target_kinetic_energy = sim->metrics(c).target_kinetic_energy;
    const control::CapturePreparation& p = sim->spec().characters[c].preparation;
    if (p.leading_frames > 0 && !args.quiet) {
      std::fprintf(stderr, "%s: skipped the capture's first %d frames (%.3f s): a pasted-on pose\n",
                   sim->spec().characters[c].name.c_str(), p.leading_frames, p.leading_time);
    }
  }
  record_events();
  record_frame();
  next_frame += frame_interval;
  for (long i = 0; i < steps; ++i) {
    for (std::optional<control::LsStream>& stream : streams) {
      if (stream) stream->ComposeAhead(*sim, sim->time() + scene->timestep);
    }
    sim->Step();
    record_events();
    for (int c = 0; c < sim->num_characters(); ++c) {
      const control::CharacterMetrics& m = sim->metrics(c);
      recorded[c].error_sum += m.tracking_error_mean;
      recorded[c].error_max = std::max(recorded[c].error_max, m.tracking_error_max);
      ++recorded[c].steps;
      Recorded& r = recorded[c];
      for (std::size_t g = 0; g < m.grip_errors.size(); ++g) {
        if (std::isnan(m.grip_errors[g])) continue;  // not holding
        r.grip_error_max[g] = std::max(r.grip_error_max[g], m.grip_errors[g]);
        r.grip_error_sum[g] += m.grip_errors[g];
        ++r.grip_steps[g];
      }
    }
    if (sim->time() + 0.5 * scene->timestep >= next_frame) {
      record_frame();
      next_frame += frame_interval;
    }
    const int percent = static_cast<int>(100 * (i + 1) / steps);
    if (progress && percent != last_percent) {
      std::fprintf(stderr, "\rsimulating %s: %3d%% (%.2f of %.2f s)", args.scene.c_str(), percent,
                   sim->time(), scene->duration);
      last_percent = percent;
    }
  }
  if (progress) std::fprintf(stderr, "\n");
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  // outputs, each written atomically
  const std::filesystem::path out(args.output);
  nlohmann::json characters = nlohmann::json::array();
  for (int c = 0; c < sim->num_characters(); ++c) {
    const std::string& name = sim->spec().characters[c].name;
    const Recorded& r = recorded[c];
    if (auto st = io::WriteBvh(r.simulated, out / (name + ".bvh"),
                               io::BvhWriteOptions{.scale = r.file_scale});
        !st) {
      return Fail(st.error().message());
    }
    if (auto st = io::WriteGlb(r.simulated, out / (name + ".glb")); !st) {
      return Fail(st.error().message());
    }
    nlohmann::json ls = nullptr;
    if (sim->spec().characters[c].ls) {
      ls = LsSummary(sim->spec().characters[c], ls_frames_of(c), ls_followed[c]);
      ls["simulated_constraint_error_max_m"] = r.ls_simulated_error_max;
    }
    // grips: how well the hand held on, and for how long
    nlohmann::json grips = nlohmann::json::array();
    const control::CharacterSetup& setup = sim->spec().characters[c];
    for (std::size_t g = 0; g < setup.grips.size(); ++g) {
      const long held = r.grip_steps[g];
      grips.push_back({{"body", setup.body.bodies[setup.grips[g].body].name},
                       {"target",
                        {setup.grips[g].target_w.x(), setup.grips[g].target_w.y(),
                         setup.grips[g].target_w.z()}},
                       {"held_s", held * scene->timestep},
                       {"error_mean_m", held > 0 ? r.grip_error_sum[g] / held : 0.0},
                       {"error_max_m", held > 0 ? r.grip_error_max[g] : 0.0}});
    }
    // the supervisor: every switch, and the momentum the character had at it
    nlohmann::json switches = nullptr;
    if (const supervisor::Supervisor* sup = (*supervisors)[c]) {
      switches = nlohmann::json::array();
      for (const supervisor::ControllerSwitch& w : sup->switches()) {
        switches.push_back({{"time_s", w.time},
                            {"from", sup->controller(w.from).name()},
                            {"to", sup->controller(w.to).name()},
                            {"transition", supervisor::TransitionName(w.transition)},
                            {"reason", w.reason}});
      }
    }
    characters.push_back({{"name", name},
                          {"controller_switches", switches},
                          {"ls", ls},
                          {"grips", grips},
                          {"tracking_error_mean_m", r.steps ? r.error_sum / r.steps : 0.0},
                          {"tracking_error_max_m", r.error_max},
                          {"fell", sim->metrics(c).has_fallen},
                          {"falls", r.falls},
                          {"divergences", r.divergences},
                          {"support", HonestySummary(*sim, c, r)},
                          {"bvh", (out / (name + ".bvh")).string()},
                          {"glb", (out / (name + ".glb")).string()}});
  }
  nlohmann::json summary{{"scene", args.scene},
                         {"sim_time_s", sim->time()},
                         {"wall_time_s", wall},
                         {"realtime_factor", wall > 0 ? sim->time() / wall : 0.0},
                         {"steps", steps},
                         {"timestep_s", scene->timestep},
                         {"characters", characters},
                         {"metrics", (out / "metrics.csv").string()},
                         {"events", (out / "events.jsonl").string()}};
  for (const auto& [file, text] : {std::pair{"metrics.csv", csv},
                                   {"events.jsonl", events_jsonl},
                                   {"summary.json", summary.dump(2) + "\n"}}) {
    if (auto st = io::WriteFileAtomic(out / file, text); !st) return Fail(st.error().message());
  }
#ifdef TANDEM_WITH_SERVER
  // the replay needs the bundled viewer; without it the run's other outputs still stand
  if (auto html = replay.Html(TANDEM_VIEWER_DIR); !html) {
    std::fprintf(stderr, "tandem: no replay.html: %s\n", html.error().message().c_str());
  } else if (auto st = io::WriteFileAtomic(out / "replay.html", *html); !st) {
    return Fail(st.error().message());
  }
#endif
  // what the summary line does not say: a motion that ended early, a character left to physics
  for (int c = 0; c < sim->num_characters(); ++c) {
    if (args.quiet) break;
    const control::CharacterTotals& t = sim->totals(c);
    const std::string& name = sim->spec().characters[c].name;
    if (t.motion_end_time >= 0) {
      std::fprintf(stderr,
                   "%s: the motion ended at %.2f s, before the scene's %.2f s: its last "
                   "pose was held\n",
                   name.c_str(), t.motion_end_time, sim->time());
    }
    if (t.released_time > 0) {
      std::fprintf(stderr,
                   "%s: touched nothing for longer than its motion flies (%.2f s): left "
                   "to physics for %.2f s\n",
                   name.c_str(), t.longest_unsupported, t.released_time);
    }
  }
  if (args.json) {
    std::printf("%s\n", summary.dump(2).c_str());
  } else {
    for (const auto& c : characters) {
      std::printf("%s: tracking error mean %.1f cm, max %.1f cm, %s, %d divergences\n",
                  c["name"].get<std::string>().c_str(),
                  100 * c["tracking_error_mean_m"].get<double>(),
                  100 * c["tracking_error_max_m"].get<double>(),
                  c["fell"].get<bool>() ? "fell" : "did not fall", c["divergences"].get<int>());
    }
    std::printf("simulated %.2f s in %.2f s (%.1fx real time); outputs in %s\n", sim->time(), wall,
                wall > 0 ? sim->time() / wall : 0.0, args.output.c_str());
  }
  return 0;
}

}  // namespace

CommandRunner AddRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Simulate a scene offline and write its outputs");
  cmd->add_option("scene", args->scene, "Scene file (TOML, docs/scene-format.md)")->required();
  cmd->add_option("-o,--output", args->output, "Output folder")->required();
  cmd->add_option("--motion", args->motion, "BVH replacing the first character's motion");
  cmd->add_option("--duration", args->duration, "Simulated seconds (overrides the scene)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--json", args->json, "Print the summary as JSON (keys in docs/cli.md)");
  cmd->add_flag("--quiet", args->quiet, "No progress line");
  return [args] { return RunScene(*args); };
}

}  // namespace tandem::apps
