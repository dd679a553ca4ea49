#include "tandem/cipc/model_file.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>

namespace tandem::cipc {
namespace {

using nlohmann::json;

// Reads a file's keys; the key being read is kept for the error (json::at and get throw).
class Reader {
 public:
  explicit Reader(std::string_view source) : source_(source) {}

  Error Fail(const std::string& where, const std::string& why) const {
    return Error{.what = "cannot read the CIPC model",
                 .where = fmt::format("{}: {}", source_, where),
                 .why = why};
  }
  // The number at `key` of `object`, whose own key is `parent` ("" for the file's top level);
  // throws json's errors for a missing key or a non-object (the caller names where()), a
  // Refusal for another type. A parsed JSON number is finite (1e400 does not parse).
  double Field(const json& object, const char* key, const std::string& parent) {
    const std::string where = parent.empty() ? key : parent + "." + key;
    return Number(At(object, key, where), where);
  }
  double Number(const json& v, const std::string& where) {
    where_ = where;
    if (!v.is_number()) throw Refusal{where, "must be a number"};
    return v.get<double>();  // a parsed JSON number is finite
  }
  template <std::size_t N>
  std::array<double, N> Numbers(const json& v, const std::string& where) {
    where_ = where;
    if (!v.is_array() || v.size() != N) throw Refusal{where, fmt::format("must be {} numbers", N)};
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = Number(v[i], where);
    return out;
  }
  std::string String(const json& v, const std::string& where) {
    where_ = where;
    if (!v.is_string()) throw Refusal{where, "must be a string"};
    return v.get<std::string>();
  }
  // The key about to be read with json::at (named if it is missing).
  const json& At(const json& j, const char* key, std::string where) {
    where_ = std::move(where);
    return j.at(key);
  }
  const json& At(const json& j, std::size_t i, std::string where) {
    where_ = std::move(where);
    return j.at(i);
  }
  const std::string& where() const { return where_; }

  struct Refusal {
    std::string where, why;
  };

 private:
  std::string_view source_;
  std::string where_ = "(file)";
};

json Points(const std::vector<Vec2>& points) {
  json out = json::array();
  for (const Vec2& p : points) out.push_back({p.x(), p.y()});
  return out;
}

}  // namespace

std::string CipcModelToJson(const PairCapture& capture, const CipcFit& fit,
                            const FitOptions& options, const models::BalanceWeights& weights,
                            double total_mass, const std::array<std::string, 2>& take_paths) {
  json pendulums = json::array();
  for (int c = 0; c < 2; ++c) {
    const models::CartPendulumParams& p = fit.model.pendulums[c];
    const models::BalanceController& b = fit.model.balance[c];
    pendulums.push_back({{"take", capture.names[c]},
                         {"cart_mass_kg", p.cart_mass},
                         {"pendulum_mass_kg", p.pendulum_mass},
                         {"length_m", p.length},
                         {"gravity_m_s2", p.gravity},
                         {"lqr_gain", {b.k(0), b.k(1), b.k(2)}},
                         {"care_residual", b.care_residual}});
  }
  const InteractionGains& g = fit.model.gains;
  json keyframes = json::array();
  for (const CipcKeyframe& k : fit.keyframes) {
    json both = json::array();
    for (const InteractionParams& p : k.params) {
      both.push_back({{"desired_distance_m", p.desired_distance},
                      {"desired_angular_velocity_rad_s", p.desired_angular_velocity},
                      {"feedforward_forward_m_s", p.feedforward_forward},
                      {"feedforward_lateral_m_s", p.feedforward_lateral}});
    }
    keyframes.push_back({{"time_s", k.time}, {"characters", both}});
  }
  json reference = json::array();
  for (int c = 0; c < 2; ++c) {
    std::vector<Vec2> cart(fit.states.size());
    json lean = json::array();
    for (std::size_t k = 0; k < fit.states.size(); ++k) {
      cart[k] = fit.states[k].pendulums[c].Cart();
      lean.push_back(
          {fit.states[k].pendulums[c].axes[0].angle, fit.states[k].pendulums[c].axes[1].angle});
    }
    reference.push_back({{"pendulum_com_m", Points(fit.pendulum_com[c])},
                         {"cart_m", Points(cart)},
                         {"lean_rad", lean},
                         {"captured_com_m", Points(capture.com[c])},
                         {"captured_com_height_m", capture.com_height[c]}});
  }
  json start = json::array();
  for (const PlanarPendulum& p : fit.states.front().pendulums) {
    json axes = json::array();
    for (const models::CartPendulumState& a : p.axes) {
      axes.push_back({a.position, a.velocity, a.angle, a.angular_velocity});
    }
    start.push_back(axes);
  }
  const json model{
      {"format", "tandem-cipc-model"},
      {"version", kCipcModelVersion},
      {"takes", capture.names},
      {"take_paths", take_paths},
      {"dynamics", fit.model.dynamics == PendulumDynamics::kLinear ? "linear" : "exact"},
      {"lqr_weights",
       {{"velocity", weights.velocity},
        {"mass_velocity", weights.mass_velocity},
        {"angle", weights.angle},
        {"angular_velocity", weights.angular_velocity},
        {"force", weights.force}}},
      {"start_state", start},
      {"frame_rate_hz", capture.frame_rate},
      {"num_frames", capture.num_frames},
      {"duration_s", capture.duration()},
      {"total_mass_kg", total_mass},
      {"pendulums", pendulums},
      {"gains",
       {{"k1_distance_1_s", g.distance},
        {"k3_angular_m", g.angular},
        {"min_radius_m", g.min_radius},
        {"max_speed_m_s", g.max_speed}}},
      {"fit_options",
       {{"keyframe_interval_s", options.keyframe_interval},
        {"stage_keyframes", options.stage_keyframes},
        {"window_keyframes", options.window_keyframes},
        {"max_iterations", options.max_iterations},
        {"regularization", options.regularization},
        {"lean_weight", options.lean_weight}}},
      {"keyframes", keyframes},
      {"reference", reference},
      {"figures",
       {{"com_rms_m", fit.com_rms_m},
        {"com_max_m", fit.com_max_m},
        {"fit_seconds", fit.fit_seconds},
        {"fit_cpu_seconds", fit.fit_cpu_seconds},
        {"realtime_factor", fit.realtime_factor},
        {"stages", fit.stages}}}};
  return model.dump();
}

Result<CipcModelFile> CipcModelFromJson(std::string_view text, std::string_view source) {
  Reader r(source);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    // parse_error, and out_of_range for a number no double holds ("1e400")
    return r.Fail("(file)", fmt::format("not a JSON object ({})", e.what()));
  }
  if (!j.is_object()) return r.Fail("(file)", "not a JSON object");
  if (!j.contains("format") || j["format"] != "tandem-cipc-model") {
    return r.Fail("format", "is not \"tandem-cipc-model\" (written by tandem cipc analyze?)");
  }
  const json* version = j.contains("version") ? &j["version"] : nullptr;
  if (!version || !version->is_number_integer()) {
    return r.Fail("version", "missing or not an integer");
  }
  if (*version != kCipcModelVersion) {
    const bool older = *version < kCipcModelVersion;
    return r.Fail("version", fmt::format("is {}, this tandem reads version {}{}", version->dump(),
                                         kCipcModelVersion,
                                         older ? " (older files simulate the exact pendulum and "
                                                 "have no start state); re-run tandem cipc analyze"
                                               : ""));
  }
  CipcModelFile m;
  try {
    m.reference.frame_rate = r.Field(j, "frame_rate_hz", "");
    // an integer in range first: get<int> of 1e10 is undefined behaviour
    const json& frames = r.At(j, "num_frames", "num_frames");
    const bool integer =
        frames.is_number_integer() && frames >= 2 && frames <= std::numeric_limits<int>::max();
    const int n = integer ? frames.get<int>() : 0;
    if (!(m.reference.frame_rate > 0) || n < 2) {
      return r.Fail("frame_rate_hz / num_frames", "must be > 0 and an integer >= 2");
    }
    m.total_mass = r.Field(j, "total_mass_kg", "");
    if (!(m.total_mass > 0)) return r.Fail("total_mass_kg", "must be > 0");
    for (const char* key : {"takes", "take_paths"}) {
      const json& names = r.At(j, key, key);
      if (!names.is_array() || names.size() != 2) return r.Fail(key, "must be two strings");
      auto& out = std::string_view(key) == "takes" ? m.take_names : m.take_paths;
      for (int c = 0; c < 2; ++c) out[c] = r.String(names[c], fmt::format("{}[{}]", key, c));
    }
    CipcSpec spec;
    const std::string dynamics = r.String(r.At(j, "dynamics", "dynamics"), "dynamics");
    if (dynamics == "linear") {
      spec.dynamics = PendulumDynamics::kLinear;
    } else if (dynamics == "exact") {
      spec.dynamics = PendulumDynamics::kExact;
    } else {
      return r.Fail("dynamics", fmt::format("\"{}\" is not \"linear\" or \"exact\"", dynamics));
    }
    const json& pendulums = r.At(j, "pendulums", "pendulums");
    if (!pendulums.is_array() || pendulums.size() != 2) {
      return r.Fail("pendulums", "must be two pendulums");
    }
    for (int c = 0; c < 2; ++c) {
      const json& p = pendulums[c];
      const std::string at = fmt::format("pendulums[{}]", c);
      spec.pendulums[c] = {.cart_mass = r.Field(p, "cart_mass_kg", at),
                           .pendulum_mass = r.Field(p, "pendulum_mass_kg", at),
                           .length = r.Field(p, "length_m", at),
                           .gravity = r.Field(p, "gravity_m_s2", at)};
    }
    const json& w = r.At(j, "lqr_weights", "lqr_weights");
    spec.weights = {.velocity = r.Field(w, "velocity", "lqr_weights"),
                    .mass_velocity = r.Field(w, "mass_velocity", "lqr_weights"),
                    .angle = r.Field(w, "angle", "lqr_weights"),
                    .angular_velocity = r.Field(w, "angular_velocity", "lqr_weights"),
                    .force = r.Field(w, "force", "lqr_weights")};
    const json& g = r.At(j, "gains", "gains");
    spec.gains = {.distance = r.Field(g, "k1_distance_1_s", "gains"),
                  .angular = r.Field(g, "k3_angular_m", "gains"),
                  .min_radius = r.Field(g, "min_radius_m", "gains"),
                  .max_speed = r.Field(g, "max_speed_m_s", "gains")};
    auto model = MakeCipcModel(spec);
    if (!model) return r.Fail(model.error().where, model.error().why);
    m.reference.model = *model;
    for (int c = 0; c < 2; ++c) {
      const std::string where = fmt::format("pendulums[{}].lqr_gain", c);
      const auto k = r.Numbers<3>(r.At(pendulums[c], "lqr_gain", where), where);
      for (int i = 0; i < 3; ++i) {
        const double ours = model->balance[c].k(i);
        if (std::abs(k[i] - ours) > 1e-6 * std::max(1.0, std::abs(ours))) {
          return r.Fail(
              where, fmt::format("({}, {}, {}) is not the LQR gain of the file's pendulum "
                                 "and weights ({:.6g}, {:.6g}, {:.6g}): edited by hand?",
                                 k[0], k[1], k[2], model->balance[c].k(0), model->balance[c].k(1),
                                 model->balance[c].k(2)));
        }
      }
    }
    for (int c = 0; c < 2; ++c) {
      for (int a = 0; a < 2; ++a) {
        const std::string where = fmt::format("start_state[{}][{}]", c, a);
        const json& state = r.At(r.At(r.At(j, "start_state", where), c, where), a, where);
        const auto s = r.Numbers<4>(state, where);
        m.reference.start.pendulums[c].axes[a] = {
            .position = s[0], .velocity = s[1], .angle = s[2], .angular_velocity = s[3]};
      }
    }
    const json& keys = r.At(j, "keyframes", "keyframes");
    if (!keys.is_array() || keys.empty()) return r.Fail("keyframes", "must be a non-empty array");
    for (std::size_t i = 0; i < keys.size(); ++i) {
      const std::string where = fmt::format("keyframes[{}]", i);
      CipcKeyframe k;
      k.time = r.Field(keys[i], "time_s", where);
      for (int c = 0; c < 2; ++c) {
        const std::string character = fmt::format("{}.characters[{}]", where, c);
        const json& p = r.At(r.At(keys[i], "characters", character), c, character);
        k.params[c] = {
            .desired_distance = r.Field(p, "desired_distance_m", character),
            .desired_angular_velocity = r.Field(p, "desired_angular_velocity_rad_s", character),
            .feedforward_forward = r.Field(p, "feedforward_forward_m_s", character),
            .feedforward_lateral = r.Field(p, "feedforward_lateral_m_s", character)};
      }
      if (!m.reference.keyframes.empty() && !(k.time > m.reference.keyframes.back().time)) {
        return r.Fail(where + ".time_s", "keyframe times must increase");
      }
      m.reference.keyframes.push_back(k);
    }
    for (int c = 0; c < 2; ++c) {
      const std::string at = fmt::format("reference[{}]", c);
      const json& reference = r.At(r.At(j, "reference", at), c, at);
      for (const char* key : {"captured_com_m", "pendulum_com_m"}) {
        const std::string where = fmt::format("reference[{}].{}", c, key);
        const json& points = r.At(reference, key, where);
        if (!points.is_array()) return r.Fail(where, "must be an array of points");
        if (points.size() != static_cast<std::size_t>(n)) {
          return r.Fail(where, fmt::format("has {} points, num_frames is {}", points.size(), n));
        }
        auto& out =
            std::string_view(key) == "captured_com_m" ? m.captured_com[c] : m.pendulum_com[c];
        out.reserve(n);
        for (const json& p : points) {
          const auto xy = r.Numbers<2>(p, where);
          out.emplace_back(xy[0], xy[1]);
        }
      }
    }
  } catch (const Reader::Refusal& e) {
    return r.Fail(e.where, e.why);
  } catch (const json::exception& e) {
    return r.Fail(r.where(), fmt::format("missing or of the wrong type ({})", e.what()));
  }
  return m;
}

}  // namespace tandem::cipc
