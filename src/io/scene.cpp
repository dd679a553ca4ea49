#include "tandem/io/scene.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <system_error>
#include <utility>

#include "internal/example_constraints_toml.h"
#include "internal/toml_reader.h"
#include "tandem/anim/body_model.h"
#include "tandem/io/file.h"

namespace tandem::io {
namespace {

using internal::kAnyNumber;
using internal::kNonNegative;
using internal::kPositive;
using internal::kUnit;
using internal::Locator;
using internal::Range;
using internal::TableReader;
using internal::TypeName;

constexpr std::string_view kWhat = "cannot read scene";
constexpr std::size_t kMaxSceneBytes = std::size_t{16} << 20;

// The keys of each table, in the order docs/scene-format.md lists them.
constexpr std::string_view kSceneKeys[] = {"duration",    "timestep",  "gravity", "ground_friction",
                                           "output_rate", "character", "object"};
constexpr std::string_view kCharacterKeys[] = {
    "name",  "motion",     "start", "loop", "offset", "yaw",        "mass",       "mapping",
    "scale", "controller", "kd",    "ls",   "grip",   "supervisor", "controllers"};
constexpr std::string_view kSupervisorKeys[] = {"rate",          "blend", "blend_time",
                                                "kk_blend_time", "start", "passive"};
constexpr std::string_view kBlends[] = {"spline", "linear"};
// clang-format off
constexpr std::string_view kControllerDefKeys[] = {
    "name", "type", "clips", "loop", "threshold", "contact_threshold", "velocity_weight",
    "weights", "passive", "settle_time", "settle_error", "reach", "horizon", "margin"};
// clang-format on
constexpr std::string_view kControllerTypes[] = {"clip", "motion", "protective", "reflex",
                                                 "balance"};
constexpr std::string_view kGripKeys[] = {"segment", "target", "start", "end"};
constexpr std::string_view kLsKeys[] = {"actions",
                                        "action",
                                        "example",
                                        "start",
                                        "end",
                                        "loop",
                                        "halflife",
                                        "effectors",
                                        "performer_constrained",
                                        "root",
                                        "repair_iterations",
                                        "recognizer",
                                        "unrecognized",
                                        "jump_halflife",
                                        "touch_halflife",
                                        "constraint"};
constexpr std::string_view kLsRoots[] = {"example", "performer"};
constexpr std::string_view kLsUnrecognized[] = {"play", "hold"};
// clang-format off
constexpr std::string_view kKdKeys[] = {
    "y", "alpha", "y_overrides", "airborne", "max_unsupported", "through_supports", "kp", "dp",
    "max_force", "saturation_s",
    "saturation", "damping", "kq", "dq", "tracker", "strength_scale", "hit_response",
    "hit_relaxed_gain", "hit_recovery_time"};
// clang-format on
constexpr std::string_view kObjectKeys[] = {"name",         "shape",    "radius",   "half_length",
                                            "half_extents", "mass",     "dynamic",  "position",
                                            "rotation",     "velocity", "friction", "launch"};
constexpr std::string_view kLaunchKeys[] = {"time",   "position", "velocity",
                                            "target", "from",     "speed"};

constexpr std::string_view kControllers[] = {"kd", "kinematic", "ragdoll"};
constexpr std::string_view kAirborne[] = {"pure_dynamic", "from_root", "hold"};
constexpr std::string_view kSaturations[] = {"bounded", "paper"};
constexpr std::string_view kDampings[] = {"velocity_error", "absolute"};
constexpr std::string_view kTrackers[] = {"pd", "stable_pd"};
constexpr std::string_view kShapes[] = {"sphere", "box", "capsule"};

constexpr Range kTimestep{0, 0.05, true, false};

bool IsName(std::string_view name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-';
  });
}

std::string SegmentNames() {
  std::string out;
  for (int s = 0; s < anim::kNumSegments; ++s) {
    out += (s ? ", " : "") + std::string(anim::SegmentName(static_cast<anim::Segment>(s)));
  }
  return out;
}

// Resolves a path written in the scene against the scene file's folder, made absolute.
std::filesystem::path Resolve(const std::filesystem::path& scene_file, const std::string& path) {
  std::filesystem::path resolved = scene_file.parent_path() / std::filesystem::path(path);
  std::error_code ec;
  std::filesystem::path absolute = std::filesystem::absolute(resolved, ec);
  return (ec ? resolved : absolute).lexically_normal();
}

// A required or optional name: non-empty, [A-Za-z0-9_-], unique among `taken`.
Status ReadName(const TableReader& t, const std::vector<std::string>& taken, std::string* out) {
  const toml::node* node = t.Find("name");
  if (!node) return t.AtTable(fmt::format("{} is required", t.PathOf("name")));
  if (Status s = t.Text("name", out); !s) return s;
  if (!IsName(*out)) {
    return t.At(*node, fmt::format("{} '{}' may only contain letters, digits, '_' and '-'",
                                   t.PathOf("name"), *out));
  }
  const auto same = std::find(taken.begin(), taken.end(), *out);
  if (same != taken.end()) {
    return t.At(*node, fmt::format("{} '{}' is already the name of {}[{}]", t.PathOf("name"), *out,
                                   t.path().substr(0, t.path().find('[')), same - taken.begin()));
  }
  return {};
}

// A table of segment names to numbers in `range` (y_overrides, a controller's weights).
Status ReadSegmentNumbers(const Locator& locator, const TableReader& t, std::string_view key,
                          const Range& range, std::map<std::string, double>* out) {
  auto table = t.Table(key);
  if (!table) return table.error();
  if (!*table) return {};
  const TableReader o(locator, **table, t.PathOf(key));
  for (const auto& [name, value] : **table) {
    if (!anim::SegmentFromName(name.str())) {
      return locator.At(name.source(), fmt::format("{} has unknown segment '{}' (known: {})",
                                                   o.path(), name.str(), SegmentNames()));
    }
    double v = 0;
    if (Status s = o.Number(name.str(), range, &v); !s) return s;
    (*out)[std::string(name.str())] = v;
  }
  return {};
}

Status ReadKd(const Locator& locator, const toml::table& table, std::string path, SceneKd* kd) {
  const TableReader t(locator, table, std::move(path));
  if (Status s = t.CheckKeys(kKdKeys); !s) return s;
  if (Status s = t.Number("y", kUnit, &kd->y); !s) return s;
  if (Status s = t.Number("alpha", kUnit, &kd->alpha); !s) return s;
  if (Status s = ReadSegmentNumbers(locator, t, "y_overrides", kUnit, &kd->y_overrides); !s) {
    return s;
  }
  if (Status s = t.Choice("airborne", kAirborne, &kd->airborne); !s) return s;
  if (Status s = t.Number("max_unsupported", kNonNegative, &kd->max_unsupported); !s) return s;
  if (Status s = t.Boolean("through_supports", &kd->through_supports); !s) return s;
  if (Status s = t.Number("kp", kNonNegative, &kd->kp); !s) return s;
  if (Status s = t.Number("dp", kNonNegative, &kd->dp); !s) return s;
  if (Status s = t.Number("max_force", kPositive, &kd->max_force); !s) return s;
  if (Status s = t.Number("saturation_s", kPositive, &kd->saturation_s); !s) return s;
  if (Status s = t.Choice("saturation", kSaturations, &kd->saturation); !s) return s;
  if (Status s = t.Choice("damping", kDampings, &kd->damping); !s) return s;
  if (Status s = t.Number("kq", kNonNegative, &kd->kq); !s) return s;
  if (Status s = t.Number("dq", kNonNegative, &kd->dq); !s) return s;
  if (Status s = t.Choice("tracker", kTrackers, &kd->tracker); !s) return s;
  if (Status s = t.Number("strength_scale", kPositive, &kd->strength_scale); !s) return s;
  if (Status s = t.Boolean("hit_response", &kd->hit_response); !s) return s;
  if (Status s = t.Number("hit_relaxed_gain", kUnit, &kd->hit_relaxed_gain); !s) return s;
  if (Status s = t.Number("hit_recovery_time", kPositive, &kd->hit_recovery_time); !s) return s;
  return {};
}

// A list of effector names: hand_l, hand_r, foot_l, foot_r, head.
Status ReadEffectors(const TableReader& t, std::string_view key, std::vector<anim::Segment>* out) {
  const toml::node* node = t.Find(key);
  if (!node) return {};
  const toml::array* array = node->as_array();
  if (!array) {
    return t.At(*node, fmt::format("{} must be an array of effector names, got {}", t.PathOf(key),
                                   TypeName(*node)));
  }
  out->clear();
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::node& e = *array->get(i);
    const auto seg = e.is_string() ? anim::SegmentFromName(**e.as_string()) : std::nullopt;
    const bool ok = seg && (*seg == anim::Segment::kHead || *seg == anim::Segment::kHandLeft ||
                            *seg == anim::Segment::kHandRight || *seg == anim::Segment::kFootLeft ||
                            *seg == anim::Segment::kFootRight);
    if (!ok) {
      return t.At(e, fmt::format("{}[{}] must be one of hand_l, hand_r, foot_l, foot_r, head",
                                 t.PathOf(key), i));
    }
    if (std::find(out->begin(), out->end(), *seg) != out->end()) {
      return t.At(
          e, fmt::format("{}[{}] '{}' is listed twice", t.PathOf(key), i, anim::SegmentName(*seg)));
    }
    out->push_back(*seg);
  }
  return {};
}

Status ReadLs(const Locator& locator, const toml::table& table, std::string path,
              const std::filesystem::path& scene_file, SceneLs* ls) {
  const TableReader t(locator, table, std::move(path));
  if (Status s = t.CheckKeys(kLsKeys); !s) return s;
  if (t.Has("actions") == t.Has("example")) {
    return t.AtTable(
        fmt::format("{} needs the example: actions (an ACTIONS.toml, with action) or "
                    "example (a BVH), one of them",
                    t.path()));
  }
  std::string text;
  if (t.Has("actions")) {
    if (Status s = t.Text("actions", &text); !s) return s;
    ls->actions = Resolve(scene_file, text);
    if (Status s = t.Text("action", &ls->action); !s) return s;
    for (const char* key : {"start", "end"}) {
      if (t.Has(key)) {
        return t.At(*t.Find(key), fmt::format("{} is the action's business with actions: set it "
                                              "in the [[action]] table",
                                              t.PathOf(key)));
      }
    }
  } else {
    if (t.Has("action") && !t.Has("recognizer")) {
      return t.At(*t.Find("action"),
                  fmt::format("{} needs actions (an ACTIONS.toml) or recognizer (a model whose "
                              "action it names)",
                              t.PathOf("action")));
    }
    if (t.Has("recognizer") && !t.Has("action")) {
      return t.At(*t.Find("recognizer"),
                  fmt::format("{} with example needs {}: the model's action the example shows",
                              t.PathOf("recognizer"), t.PathOf("action")));
    }
    if (Status s = t.Text("action", &ls->action); !s) return s;
    if (Status s = t.Text("example", &text); !s) return s;
    ls->example = Resolve(scene_file, text);
    if (Status s = t.Number("start", kNonNegative, &ls->start); !s) return s;
    if (Status s = t.Number("end", kNonNegative, &ls->end); !s) return s;
    if (ls->start && ls->end && !(*ls->end > *ls->start)) {
      return t.At(*t.Find("end"), fmt::format("{} ({} s) must be after start ({} s)",
                                              t.PathOf("end"), *ls->end, *ls->start));
    }
  }
  if (Status s = t.Boolean("loop", &ls->loop); !s) return s;
  if (Status s = t.Number("halflife", kNonNegative, &ls->halflife); !s) return s;
  if (Status s = ReadEffectors(t, "effectors", &ls->effectors); !s) return s;
  if (ls->effectors.empty()) {
    return t.At(*t.Find("effectors"),
                fmt::format("{} must name at least one effector", t.PathOf("effectors")));
  }
  if (t.Has("performer_constrained")) {
    std::vector<anim::Segment> forced;
    if (Status s = ReadEffectors(t, "performer_constrained", &forced); !s) return s;
    ls->performer_constrained = std::move(forced);
  }
  if (Status s = t.Choice("root", kLsRoots, &ls->root); !s) return s;
  double iterations = ls->repair_iterations;
  if (Status s = t.Number("repair_iterations", Range{1, 10000}, &iterations); !s) return s;
  if (iterations != std::floor(iterations)) {
    return t.At(*t.Find("repair_iterations"),
                fmt::format("{} must be a whole number", t.PathOf("repair_iterations")));
  }
  ls->repair_iterations = static_cast<int>(iterations);
  if (t.Has("recognizer")) {
    if (Status s = t.Text("recognizer", &text); !s) return s;
    ls->recognizer = Resolve(scene_file, text);
    ls->recognizer_where = t.WhereOf("recognizer");
  } else if (t.Has("unrecognized")) {
    return t.At(*t.Find("unrecognized"),
                fmt::format("{} needs {}: it says what q_exp does while the recognizer does not "
                            "follow the performer",
                            t.PathOf("unrecognized"), t.PathOf("recognizer")));
  }
  if (Status s = t.Choice("unrecognized", kLsUnrecognized, &ls->unrecognized); !s) return s;
  if (Status s = t.Number("jump_halflife", kNonNegative, &ls->jump_halflife); !s) return s;
  if (Status s = t.Number("touch_halflife", kNonNegative, &ls->touch_halflife); !s) return s;
  ls->action_where = t.WhereOf("action");
  if (const toml::node* node = t.Find("constraint")) {
    auto constraints = internal::ReadExampleConstraints(*node, t.PathOf("constraint"), locator);
    if (!constraints) return constraints.error();
    ls->constraints = std::move(*constraints);
  }
  return {};
}

// A list of strings (names, paths).
Status ReadStrings(const TableReader& t, std::string_view key, std::vector<std::string>* out) {
  const toml::node* node = t.Find(key);
  if (!node) return {};
  const toml::array* array = node->as_array();
  if (!array) {
    return t.At(*node, fmt::format("{} must be an array of strings, got {}", t.PathOf(key),
                                   TypeName(*node)));
  }
  out->clear();
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::node& e = *array->get(i);
    if (!e.is_string() || (**e.as_string()).empty()) {
      return t.At(e, fmt::format("{}[{}] must be a non-empty string", t.PathOf(key), i));
    }
    out->push_back(**e.as_string());
  }
  return {};
}

Status ReadSupervisor(const Locator& locator, const toml::table& table, std::string path,
                      SceneSupervisor* sup) {
  const TableReader t(locator, table, std::move(path));
  if (Status s = t.CheckKeys(kSupervisorKeys); !s) return s;
  sup->where = FilePlace(locator.file(), static_cast<int>(table.source().begin.line),
                         static_cast<int>(table.source().begin.column));
  if (Status s = t.Number("rate", kPositive, &sup->rate); !s) return s;
  if (Status s = t.Choice("blend", kBlends, &sup->blend); !s) return s;
  if (Status s = t.Number("blend_time", kPositive, &sup->blend_time); !s) return s;
  if (Status s = t.Number("kk_blend_time", kPositive, &sup->kk_blend_time); !s) return s;
  if (Status s = t.Text("start", &sup->start); !s) return s;
  if (Status s = ReadStrings(t, "passive", &sup->passive); !s) return s;
  return {};
}

Status ReadControllerDef(const Locator& locator, const toml::table& table, std::string path,
                         const std::filesystem::path& scene_file,
                         const std::vector<std::string>& taken, SceneControllerDef* def) {
  const TableReader t(locator, table, std::move(path));
  if (Status s = t.CheckKeys(kControllerDefKeys); !s) return s;
  def->where = FilePlace(locator.file(), static_cast<int>(table.source().begin.line),
                         static_cast<int>(table.source().begin.column));
  if (Status s = ReadName(t, taken, &def->name); !s) return s;
  if (Status s = t.Choice("type", kControllerTypes, &def->type); !s) return s;
  std::vector<std::string> clips;
  if (Status s = ReadStrings(t, "clips", &clips); !s) return s;
  if (!clips.empty() && def->type != "clip") {
    return t.At(*t.Find("clips"),
                fmt::format("{}: only a clip controller has clips (a {} "
                            "controller plays {})",
                            t.PathOf("clips"), def->type,
                            def->type == "motion" ? "the character's own motion" : "no clip"));
  }
  for (const std::string& clip : clips) def->clips.push_back(Resolve(scene_file, clip));
  if (Status s = t.Boolean("loop", &def->loop); !s) return s;
  if (Status s = t.Number("threshold", kNonNegative, &def->threshold); !s) return s;
  if (Status s = t.Number("contact_threshold", kNonNegative, &def->contact_threshold); !s) {
    return s;
  }
  if (Status s = t.Number("velocity_weight", kNonNegative, &def->velocity_weight); !s) return s;
  if (Status s = ReadSegmentNumbers(locator, t, "weights", kNonNegative, &def->weights); !s) {
    return s;
  }
  if (Status s = ReadStrings(t, "passive", &def->passive); !s) return s;
  if (Status s = t.Number("settle_time", kPositive, &def->settle_time); !s) return s;
  if (Status s = t.Number("settle_error", kPositive, &def->settle_error); !s) return s;
  if (Status s = t.Boolean("reach", &def->reach); !s) return s;
  if (Status s = t.Number("horizon", kPositive, &def->horizon); !s) return s;
  if (Status s = t.Number("margin", kNonNegative, &def->margin); !s) return s;
  return {};
}

Status ReadCharacter(const Locator& locator, const toml::table& table, std::string path,
                     const std::filesystem::path& scene_file, const std::vector<std::string>& taken,
                     SceneCharacter* c) {
  const TableReader t(locator, table, std::move(path));
  if (Status s = t.CheckKeys(kCharacterKeys); !s) return s;
  if (Status s = ReadName(t, taken, &c->name); !s) return s;
  if (!t.Has("motion")) {
    return t.AtTable(
        fmt::format("{} is required (the BVH file the character follows)", t.PathOf("motion")));
  }
  std::string motion;
  if (Status s = t.Text("motion", &motion); !s) return s;
  c->motion = Resolve(scene_file, motion);
  if (Status s = t.Number("start", kNonNegative, &c->start); !s) return s;
  if (Status s = t.Boolean("loop", &c->loop); !s) return s;
  if (Status s = t.Vector("offset", kAnyNumber, &c->offset); !s) return s;
  if (Status s = t.Number("yaw", kAnyNumber, &c->yaw); !s) return s;
  if (Status s = t.Number("mass", kPositive, &c->mass); !s) return s;
  if (t.Has("mapping")) {
    std::string mapping;
    if (Status s = t.Text("mapping", &mapping); !s) return s;
    c->mapping = Resolve(scene_file, mapping);
  }
  if (Status s = t.Number("scale", kPositive, &c->scale); !s) return s;
  std::string controller = "kd";
  if (Status s = t.Choice("controller", kControllers, &controller); !s) return s;
  c->controller = controller == "kinematic" ? SceneController::kKinematic
                  : controller == "ragdoll" ? SceneController::kRagdoll
                                            : SceneController::kKd;
  auto kd = t.Table("kd");
  if (!kd) return kd.error();
  if (*kd) {
    if (Status s = ReadKd(locator, **kd, t.PathOf("kd"), &c->kd); !s) return s;
  }
  auto ls = t.Table("ls");
  if (!ls) return ls.error();
  if (*ls) {
    c->ls.emplace();
    if (Status s = ReadLs(locator, **ls, t.PathOf("ls"), scene_file, &*c->ls); !s) return s;
  }
  auto grips = t.Tables("grip");
  if (!grips) return grips.error();
  if (!grips->empty() && c->controller == SceneController::kKinematic) {
    return t.At(*t.Find("grip"),
                fmt::format("{} needs a simulated character (controller \"kd\" or \"ragdoll\"): a "
                            "kinematic one follows its motion and cannot hang from anything",
                            t.PathOf("grip")));
  }
  for (std::size_t i = 0; i < grips->size(); ++i) {
    const TableReader g(locator, *(*grips)[i], fmt::format("{}[{}]", t.PathOf("grip"), i));
    if (Status s = g.CheckKeys(kGripKeys); !s) return s;
    SceneGrip grip;
    for (const char* key : {"segment", "target"}) {
      if (!g.Has(key)) return g.AtTable(fmt::format("{} is required", g.PathOf(key)));
    }
    std::string segment;
    if (Status s = g.Text("segment", &segment); !s) return s;
    const auto seg = anim::SegmentFromName(segment);
    if (!seg) {
      return g.At(*g.Find("segment"), fmt::format("{} has unknown segment '{}' (known: {})",
                                                  g.PathOf("segment"), segment, SegmentNames()));
    }
    grip.segment = *seg;
    if (Status s = g.Vector("target", kAnyNumber, &grip.target); !s) return s;
    if (Status s = g.Number("start", kNonNegative, &grip.start); !s) return s;
    if (Status s = g.Number("end", kNonNegative, &grip.end); !s) return s;
    if (grip.end && *grip.end < grip.start) {
      return g.At(*g.Find("end"), fmt::format("{} is before {} ({} < {} s)", g.PathOf("end"),
                                              g.PathOf("start"), *grip.end, grip.start));
    }
    c->grips.push_back(grip);
  }
  auto supervisor = t.Table("supervisor");
  if (!supervisor) return supervisor.error();
  auto defs = t.Tables("controllers");
  if (!defs) return defs.error();
  if ((*supervisor || !defs->empty()) && c->controller != SceneController::kKd) {
    const char* key = *supervisor ? "supervisor" : "controllers";
    return t.At(*t.Find(key),
                fmt::format("{} needs controller = \"kd\": its dynamic controllers are KD "
                            "controllers (its kinematic ones play clips)",
                            t.PathOf(key)));
  }
  if (!defs->empty() && !*supervisor) {
    return t.At(*t.Find("controllers"),
                fmt::format("{} needs a [{}] to switch between them", t.PathOf("controllers"),
                            t.PathOf("supervisor")));
  }
  if (*supervisor) {
    c->supervisor.emplace();
    if (Status s = ReadSupervisor(locator, **supervisor, t.PathOf("supervisor"), &*c->supervisor);
        !s) {
      return s;
    }
  }
  std::vector<std::string> pool;
  for (std::size_t i = 0; i < defs->size(); ++i) {
    SceneControllerDef def;
    if (Status s = ReadControllerDef(locator, *(*defs)[i],
                                     fmt::format("{}[{}]", t.PathOf("controllers"), i), scene_file,
                                     pool, &def);
        !s) {
      return s;
    }
    pool.push_back(def.name);
    c->controllers.push_back(std::move(def));
  }
  if (c->supervisor && !c->supervisor->start.empty() && !pool.empty() &&
      std::find(pool.begin(), pool.end(), c->supervisor->start) == pool.end()) {
    const TableReader st(locator, **supervisor, t.PathOf("supervisor"));
    return st.At(*st.Find("start"),
                 fmt::format("{} '{}' is not a controller of the pool (known: {})",
                             st.PathOf("start"), c->supervisor->start, fmt::join(pool, ", ")));
  }
  return {};
}

Status ReadLaunch(const Locator& locator, const toml::table& table, std::string path,
                  const std::vector<SceneCharacter>& characters, SceneLaunch* launch) {
  const TableReader t(locator, table, std::move(path));
  if (Status s = t.CheckKeys(kLaunchKeys); !s) return s;
  if (Status s = t.Number("time", kNonNegative, &launch->time); !s) return s;
  const bool absolute = t.Has("position") || t.Has("velocity");
  if (t.Has("target") && absolute) {
    const char* key = t.Has("position") ? "position" : "velocity";
    return t.At(*t.Find(key),
                fmt::format("{} has both target and {}: give target (an aimed launch) or "
                            "position and velocity (an absolute launch), not both",
                            t.path(), key));
  }
  if (!t.Has("target") && !(t.Has("position") && t.Has("velocity"))) {
    const std::string missing = !absolute           ? "target, or position and velocity"
                                : t.Has("position") ? "velocity (with position)"
                                                    : "position (with velocity)";
    return t.AtTable(fmt::format("{} needs {}", t.path(), missing));
  }
  if (absolute) {
    for (const char* key : {"from", "speed"}) {
      if (t.Has(key)) {
        return t.At(*t.Find(key), fmt::format("{} applies to aimed launches (with target), not to "
                                              "absolute ones (with position and velocity)",
                                              t.PathOf(key)));
      }
    }
    if (Status s = t.Vector("position", kAnyNumber, &launch->position); !s) return s;
    if (Status s = t.Vector("velocity", kAnyNumber, &launch->velocity); !s) return s;
    return {};
  }
  std::string target;
  if (Status s = t.Text("target", &target); !s) return s;
  const toml::node& target_node = *t.Find("target");
  const auto colon = target.find(':');
  if (colon == std::string::npos || target.find(':', colon + 1) != std::string::npos) {
    return t.At(target_node,
                fmt::format("{} must be \"character:segment\" (e.g. \"actor:thorax\"), "
                            "got '{}'",
                            t.PathOf("target"), target));
  }
  const std::string character = target.substr(0, colon);
  const std::string segment = target.substr(colon + 1);
  const bool known_character =
      std::any_of(characters.begin(), characters.end(),
                  [&](const SceneCharacter& c) { return c.name == character; });
  if (!known_character) {
    std::string names;
    for (const SceneCharacter& c : characters) names += (names.empty() ? "" : ", ") + c.name;
    return t.At(target_node, fmt::format("{} names unknown character '{}' (characters: {})",
                                         t.PathOf("target"), character, names));
  }
  if (!anim::SegmentFromName(segment)) {
    return t.At(target_node, fmt::format("{} names unknown segment '{}' (known: {})",
                                         t.PathOf("target"), segment, SegmentNames()));
  }
  launch->target = target;
  if (Status s = t.Vector("from", kAnyNumber, &launch->from); !s) return s;
  if (Status s = t.Number("speed", kPositive, &launch->speed); !s) return s;
  return {};
}

Status ReadObject(const Locator& locator, const toml::table& table, std::string path,
                  const std::vector<SceneCharacter>& characters,
                  const std::vector<std::string>& taken, SceneObject* o) {
  const TableReader t(locator, table, std::move(path));
  if (Status s = t.CheckKeys(kObjectKeys); !s) return s;
  if (Status s = ReadName(t, taken, &o->name); !s) return s;
  if (Status s = t.Choice("shape", kShapes, &o->shape); !s) return s;
  // sizes that do not apply to the shape are mistakes, not silently ignored
  const struct {
    const char* key;
    bool applies;
    const char* shapes;
  } sizes[] = {{"radius", o->shape != "box", "spheres and capsules"},
               {"half_length", o->shape == "capsule", "capsules"},
               {"half_extents", o->shape == "box", "boxes"}};
  for (const auto& size : sizes) {
    if (t.Has(size.key) && !size.applies) {
      return t.At(*t.Find(size.key), fmt::format("{} applies to {}, not to shape '{}'",
                                                 t.PathOf(size.key), size.shapes, o->shape));
    }
  }
  if (Status s = t.Number("radius", kPositive, &o->radius); !s) return s;
  if (Status s = t.Number("half_length", kPositive, &o->half_length); !s) return s;
  if (Status s = t.Vector("half_extents", kPositive, &o->half_extents); !s) return s;
  if (Status s = t.Number("mass", kPositive, &o->mass); !s) return s;
  if (Status s = t.Boolean("dynamic", &o->dynamic); !s) return s;
  if (Status s = t.Vector("position", kAnyNumber, &o->position); !s) return s;
  if (Status s = t.Vector("rotation", kAnyNumber, &o->rotation); !s) return s;
  if (t.Has("velocity") && !o->dynamic) {
    return t.At(*t.Find("velocity"), fmt::format("{} needs a dynamic object ({}.dynamic is false)",
                                                 t.PathOf("velocity"), t.path()));
  }
  if (Status s = t.Vector("velocity", kAnyNumber, &o->velocity); !s) return s;
  if (Status s = t.Number("friction", kNonNegative, &o->friction); !s) return s;
  auto launches = t.Tables("launch");
  if (!launches) return launches.error();
  if (!launches->empty() && !o->dynamic) {
    return t.At(*t.Find("launch"), fmt::format("{} needs a dynamic object ({}.dynamic is false)",
                                               t.PathOf("launch"), t.path()));
  }
  for (std::size_t i = 0; i < launches->size(); ++i) {
    SceneLaunch launch;
    if (Status s = ReadLaunch(locator, *(*launches)[i],
                              fmt::format("{}[{}]", t.PathOf("launch"), i), characters, &launch);
        !s) {
      return s;
    }
    o->launches.push_back(std::move(launch));
  }
  return {};
}

}  // namespace

Result<Scene> ParseScene(std::string_view text, const std::filesystem::path& file) {
  const std::string file_name = file.string();
  const Locator locator(std::string(kWhat), file_name);
  toml::table table;
  try {
    table = toml::parse(text, std::string_view(file_name));
  } catch (const toml::parse_error& e) {
    return locator.At(e.source(), std::string(e.description()));
  }

  Scene scene;
  scene.file = file;
  const TableReader t(locator, table, "");
  if (Status s = t.CheckKeys(kSceneKeys); !s) return s.error();
  if (Status s = t.Number("duration", kPositive, &scene.duration); !s) return s.error();
  if (Status s = t.Number("timestep", kTimestep, &scene.timestep); !s) return s.error();
  if (Status s = t.Vector("gravity", kAnyNumber, &scene.gravity); !s) return s.error();
  if (Status s = t.Number("ground_friction", kPositive, &scene.ground_friction); !s) {
    return s.error();
  }
  if (Status s = t.Number("output_rate", kPositive, &scene.output_rate); !s) return s.error();

  auto characters = t.Tables("character");
  if (!characters) return characters.error();
  if (characters->empty()) {
    return t.AtTable("the scene needs at least one [[character]] section");
  }
  std::vector<std::string> names;
  for (std::size_t i = 0; i < characters->size(); ++i) {
    SceneCharacter c;
    if (Status s = ReadCharacter(locator, *(*characters)[i], fmt::format("character[{}]", i), file,
                                 names, &c);
        !s) {
      return s.error();
    }
    names.push_back(c.name);
    scene.characters.push_back(std::move(c));
  }

  auto objects = t.Tables("object");
  if (!objects) return objects.error();
  names.clear();
  for (std::size_t i = 0; i < objects->size(); ++i) {
    SceneObject o;
    if (Status s = ReadObject(locator, *(*objects)[i], fmt::format("object[{}]", i),
                              scene.characters, names, &o);
        !s) {
      return s.error();
    }
    names.push_back(o.name);
    scene.objects.push_back(std::move(o));
  }
  return scene;
}

Result<Scene> ReadScene(const std::filesystem::path& file) {
  auto text = ReadFile(file, kMaxSceneBytes);
  if (!text) {
    Error e = text.error();
    e.what = std::string(kWhat);
    return e;
  }
  return ParseScene(*text, file);
}

}  // namespace tandem::io
