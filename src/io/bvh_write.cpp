// BVH writer: the skeleton's own layout, frames turned back into the file's Euler angles.
#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <string>

#include "tandem/io/bvh.h"
#include "tandem/io/file.h"
#include "y_up.h"

namespace tandem::io {
namespace {

constexpr std::string_view kWhat = "cannot write BVH";
constexpr double kRadToDeg = 180.0 / kPi;

// Appends a fixed-point number with trailing zeros removed ("1.500000" -> "1.5", "-0.0" -> "0").
void AppendNumber(std::string& out, double value, int decimals) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), value, std::chars_format::fixed, decimals);
  if (ec != std::errc()) {
    // only for magnitudes beyond 1e40; scientific notation is still valid BVH
    end = std::to_chars(buf, buf + sizeof(buf), value).ptr;
  }
  std::string_view s(buf, end - buf);
  if (s.find('.') != std::string_view::npos) {
    while (s.back() == '0') s.remove_suffix(1);
    if (s.back() == '.') s.remove_suffix(1);
  }
  if (s == "-0") s = "0";
  out.append(s);
}

// Wraps an angle [rad] to within pi of a reference, so curves stay continuous.
double Unwrap(double angle, double reference) {
  return angle - 2.0 * kPi * std::round((angle - reference) / (2.0 * kPi));
}

double WrapPi(double angle) { return Unwrap(angle, 0.0); }

// Euler angles of one joint's rotation in its channel order, frame after frame.
class EulerTrack {
 public:
  explicit EulerTrack(std::vector<int> axes) : axes_(std::move(axes)) {}

  // Angles [rad] (one per rotation channel) with q_file = R_a0(x0) R_a1(x1) ...; false if the
  // channel sequence cannot express rotations in general.
  bool Solve(const Quat& q_file, double out[3]) {
    const std::size_t n = axes_.size();
    if (n == 0) return true;
    if (n == 1) {
      // the twist about the one axis
      const int a = axes_[0];
      double angle = 2.0 * std::atan2(q_file.vec()[a], q_file.w());
      out[0] = has_previous_ ? Unwrap(angle, previous_[0]) : WrapPi(angle);
      Remember(out);
      return true;
    }
    int a0 = axes_[0], a1 = axes_[1], a2 = n == 3 ? axes_[2] : 3 - axes_[0] - axes_[1];
    if (a0 == a1 || a1 == a2) return false;
    const bool proper = a0 == a2;  // e.g. Z X Z
    const Vec3 e = q_file.toRotationMatrix().eulerAngles(a0, a1, a2);
    // the two angle triples that give every rotation
    const Vec3 first(e[0], e[1], e[2]);
    const Vec3 second(e[0] + kPi, proper ? -e[1] : kPi - e[1], e[2] + kPi);
    Vec3 best;
    if (has_previous_) {
      double best_cost = std::numeric_limits<double>::infinity();
      for (const Vec3& candidate : {first, second}) {
        Vec3 c;
        for (int k = 0; k < 3; ++k) c[k] = Unwrap(candidate[k], previous_[k]);
        const double cost = (c - Vec3(previous_[0], previous_[1], previous_[2])).squaredNorm();
        if (cost < best_cost) {
          best_cost = cost;
          best = c;
        }
      }
    } else {
      // the conventional range: middle angle within +-90 degrees (Tait-Bryan) or >= 0 (proper)
      const Vec3 w1(WrapPi(first[0]), WrapPi(first[1]), WrapPi(first[2]));
      const Vec3 w2(WrapPi(second[0]), WrapPi(second[1]), WrapPi(second[2]));
      const bool first_ok = proper ? w1[1] >= 0 : std::abs(w1[1]) <= kPi / 2;
      best = first_ok ? w1 : w2;
    }
    for (std::size_t k = 0; k < n; ++k) out[k] = best[k];
    // a two-channel joint keeps its third angle (ideally zero) for continuity only
    previous_[0] = best[0];
    previous_[1] = best[1];
    previous_[2] = best[2];
    has_previous_ = true;
    return true;
  }

 private:
  void Remember(const double angles[3]) {
    previous_[0] = angles[0];
    has_previous_ = true;
  }

  std::vector<int> axes_;
  double previous_[3] = {0, 0, 0};
  bool has_previous_ = false;
};

void Indent(std::string& out, int depth) { out.append(static_cast<std::size_t>(depth), '\t'); }

}  // namespace

Result<std::string> FormatBvh(const anim::Motion& motion, const BvhWriteOptions& options) {
  const anim::Skeleton& sk = motion.skeleton;
  if (!sk.Validate()) return Error{std::string(kWhat), "motion", "the skeleton is inconsistent"};
  if (!(options.scale > 0 && std::isfinite(options.scale))) {
    return Error{std::string(kWhat), "scale",
                 fmt::format("scale must be positive metres per unit, got {}", options.scale)};
  }
  if (motion.num_frames < 1) return Error{std::string(kWhat), "motion", "the motion has no frames"};
  const int nj = sk.num_joints();
  const double inv_scale = 1.0 / options.scale;
  // 1e-8 m resolution whatever the unit, so write -> read stays within 1e-6 m
  const int length_decimals =
      std::clamp(static_cast<int>(std::ceil(-std::log10(1e-8 / options.scale))), 0, 12);
  constexpr int kAngleDecimals = 6;  // 1e-6 degree, far below the 1e-6 rad round-trip bound

  std::string out;
  out.reserve(static_cast<std::size_t>(motion.num_frames) * sk.num_channels() * 10 + 4096);

  // hierarchy: children are written inside their parent's braces, in index order
  out += "HIERARCHY\n";
  std::vector<int> open;  // joints whose '}' is pending
  auto close_until = [&](int parent) {
    while (!open.empty() && open.back() != parent) {
      Indent(out, static_cast<int>(open.size()) - 1);
      out += "}\n";
      open.pop_back();
    }
  };
  for (int j = 0; j < nj; ++j) {
    close_until(sk.parents[j]);
    const int depth = static_cast<int>(open.size());
    Indent(out, depth);
    out += j == 0 ? "ROOT " : "JOINT ";
    out += sk.names[j];
    out += '\n';
    Indent(out, depth);
    out += "{\n";
    Indent(out, depth + 1);
    out += "OFFSET";
    const Vec3 offset = yup::ToFilePosition(sk.rest_offsets[j]) * inv_scale;
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      AppendNumber(out, offset[k], length_decimals);
    }
    out += '\n';
    Indent(out, depth + 1);
    out += fmt::format("CHANNELS {}", sk.channels[j].size());
    for (anim::Channel c : sk.channels[j]) {
      out += ' ';
      out += anim::ChannelName(c);
    }
    out += '\n';
    if (sk.end_sites[j]) {
      Indent(out, depth + 1);
      out += "End Site\n";
      Indent(out, depth + 1);
      out += "{\n";
      Indent(out, depth + 2);
      out += "OFFSET";
      const Vec3 tip = yup::ToFilePosition(*sk.end_sites[j]) * inv_scale;
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        AppendNumber(out, tip[k], length_decimals);
      }
      out += '\n';
      Indent(out, depth + 1);
      out += "}\n";
    }
    open.push_back(j);
  }
  close_until(-1);

  out += "MOTION\n";
  out += fmt::format("Frames: {}\n", motion.num_frames);
  out += fmt::format("Frame Time: {:.10g}\n", 1.0 / motion.frame_rate);

  std::vector<EulerTrack> tracks;
  std::vector<Vec3> offsets_file(nj);
  for (int j = 0; j < nj; ++j) {
    std::vector<int> axes;
    for (anim::Channel c : sk.channels[j]) {
      if (!anim::IsPositionChannel(c)) axes.push_back(anim::ChannelAxis(c));
    }
    tracks.emplace_back(std::move(axes));
    offsets_file[j] = yup::ToFilePosition(sk.rest_offsets[j]) * inv_scale;
  }

  const auto translations = motion.translation_frames();
  const auto rotations = motion.rotation_frames();
  for (int f = 0; f < motion.num_frames; ++f) {
    bool first_value = true;
    for (int j = 0; j < nj; ++j) {
      const Vec3 p = yup::ToFilePosition(translations(f, j)) * inv_scale;
      double angles[3] = {0, 0, 0};
      if (!tracks[j].Solve(yup::ToFileRotation(rotations(f, j)), angles)) {
        return Error{std::string(kWhat), fmt::format("joint '{}'", sk.names[j]),
                     "its rotation channels repeat an axis back to back and cannot express "
                     "a general rotation"};
      }
      int angle_index = 0;
      for (anim::Channel c : sk.channels[j]) {
        if (!first_value) out += ' ';
        first_value = false;
        const int axis = anim::ChannelAxis(c);
        if (anim::IsPositionChannel(c)) {
          const double v = j == 0 ? p[axis] - offsets_file[j][axis] : p[axis];
          AppendNumber(out, v, length_decimals);
        } else {
          AppendNumber(out, angles[angle_index++] * kRadToDeg, kAngleDecimals);
        }
      }
    }
    out += '\n';
  }
  return out;
}

Status WriteBvh(const anim::Motion& motion, const std::filesystem::path& path,
                const BvhWriteOptions& options) {
  auto text = FormatBvh(motion, options);
  if (!text) {
    Error e = text.error();
    if (e.where.empty()) e.where = path.string();
    return e;
  }
  return WriteFileAtomic(path, *text);
}

}  // namespace tandem::io
