// BVH reader: a hand-written scanner over the whole file held in memory.
//
// The hierarchy is read token by token (braces may share a line with anything); the motion
// section line by line, because a frame is exactly one line. Numbers are parsed with
// std::from_chars (locale-free, exact) and converted to Z-up metres and quaternions as they come,
// so a frame is never stored twice.
#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <string>

#include "tandem/anim/kinematics.h"
#include "tandem/io/bvh.h"
#include "tandem/io/file.h"
#include "y_up.h"

namespace tandem::io {
namespace {

constexpr std::string_view kWhat = "cannot read BVH";

struct Token {
  std::string_view text;
  int line = 0;
  int column = 0;
};

// Walks the text keeping line and column numbers (1-based). CRLF, LF and a lone CR each end a line.
class Scanner {
 public:
  Scanner(std::string_view text, std::string_view name) : text_(text), name_(name) {}

  Error ErrorAt(int line, int column, std::string why) const {
    return MakeFileError(std::string(kWhat), std::string(name_), line, column, std::move(why));
  }
  Error ErrorHere(std::string why) const { return ErrorAt(line_, column(), std::move(why)); }

  int line() const { return line_; }
  int column() const { return static_cast<int>(pos_ - line_start_) + 1; }
  bool AtEnd() const { return pos_ >= text_.size(); }
  std::size_t remaining() const { return text_.size() - pos_; }

  // Skips spaces and tabs, not line ends.
  void SkipBlanks() {
    while (pos_ < text_.size() && IsBlank(text_[pos_])) ++pos_;
  }
  // Skips all whitespace including line ends.
  void SkipSpace() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (IsBlank(c)) {
        ++pos_;
      } else if (c == '\n' || c == '\r') {
        NewLine();
      } else {
        break;
      }
    }
  }
  bool AtLineEnd() const {
    return pos_ >= text_.size() || text_[pos_] == '\n' || text_[pos_] == '\r';
  }
  // Consumes one line end (CRLF, LF or CR) if there is one.
  void NewLine() {
    if (pos_ >= text_.size()) return;
    if (text_[pos_] == '\r' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '\n') ++pos_;
    ++pos_;
    ++line_;
    line_start_ = pos_;
  }

  // Next whitespace-separated token; braces are tokens of their own even when attached.
  Token Next() {
    SkipSpace();
    Token t{{}, line_, column()};
    if (pos_ >= text_.size()) return t;
    const std::size_t start = pos_;
    if (text_[pos_] == '{' || text_[pos_] == '}') {
      ++pos_;
    } else {
      while (pos_ < text_.size() && !IsSpace(text_[pos_]) && text_[pos_] != '{' &&
             text_[pos_] != '}') {
        ++pos_;
      }
    }
    t.text = text_.substr(start, pos_ - start);
    return t;
  }

  // The rest of the current line up to a '{' or the line end, trimmed (joint names may hold
  // spaces). Leaves the cursor before the '{' or the line end.
  Token RestOfLineName() {
    SkipBlanks();
    Token t{{}, line_, column()};
    const std::size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '\r' &&
           text_[pos_] != '{') {
      ++pos_;
    }
    std::size_t end = pos_;
    while (end > start && IsBlank(text_[end - 1])) --end;
    t.text = text_.substr(start, end - start);
    return t;
  }

  // Parses one number at the cursor; `ok` false with the error set if it is not a finite number.
  bool Number(double& out, Error& error) {
    const std::size_t start = pos_;
    const int col = column();
    const char* first = text_.data() + pos_;
    const char* last = text_.data() + text_.size();
    // from_chars rejects a leading '+', which some writers emit
    if (first < last && *first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, last, out);
    const bool ended = ptr == last || IsSpace(*ptr) || *ptr == '{' || *ptr == '}';
    if (ec == std::errc() && ended && std::isfinite(out)) {
      pos_ = static_cast<std::size_t>(ptr - text_.data());
      return true;
    }
    // take the whole token for the message
    std::size_t end = start;
    while (end < text_.size() && !IsSpace(text_[end])) ++end;
    const std::string token(text_.substr(start, std::min<std::size_t>(end - start, 40)));
    if (ec == std::errc::result_out_of_range || (ec == std::errc() && ended)) {
      error = ErrorAt(line_, col, fmt::format("value '{}' is not a finite number", token));
    } else {
      error = ErrorAt(line_, col, fmt::format("expected a number, found '{}'", token));
    }
    return false;
  }

  static bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\f' || c == '\v'; }
  static bool IsSpace(char c) { return IsBlank(c) || c == '\n' || c == '\r'; }

 private:
  std::string_view text_;
  std::string_view name_;
  std::size_t pos_ = 0;
  std::size_t line_start_ = 0;
  int line_ = 1;
};

bool EqualsNoCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return (x | 0x20) == (y | 0x20);
         });
}

std::optional<anim::Channel> ParseChannel(std::string_view s) {
  using anim::Channel;
  static constexpr std::pair<std::string_view, Channel> kNames[] = {
      {"Xposition", Channel::kXposition}, {"Yposition", Channel::kYposition},
      {"Zposition", Channel::kZposition}, {"Xrotation", Channel::kXrotation},
      {"Yrotation", Channel::kYrotation}, {"Zrotation", Channel::kZrotation}};
  for (const auto& [name, c] : kNames) {
    if (EqualsNoCase(s, name)) return c;
  }
  return std::nullopt;
}

std::string Quoted(std::string_view s) {
  return s.empty() ? "end of file" : fmt::format("'{}'", s.substr(0, 40));
}

// The hierarchy as the file states it: lengths in file units, Y up.
struct RawJoint {
  std::string name;
  int parent = -1;
  Vec3 offset = Vec3::Zero();
  std::vector<anim::Channel> channels;
  std::optional<Vec3> end_site;
};

class Reader {
 public:
  Reader(std::string_view text, std::string_view name, const BvhReadOptions& options)
      : s_(text, name), options_(options) {}

  Result<BvhClip> Read() {
    if (auto status = ReadHierarchy(); !status) return status.error();
    if (auto status = ReadMotionHeader(); !status) return status.error();
    if (auto status = ReadFrames(); !status) return status.error();
    return std::move(clip_);
  }

 private:
  Status Expect(std::string_view keyword, std::string_view context) {
    const Token t = s_.Next();
    if (!EqualsNoCase(t.text, keyword)) {
      return s_.ErrorAt(
          t.line, t.column,
          fmt::format("expected '{}' {}, found {}", keyword, context, Quoted(t.text)));
    }
    return {};
  }

  Status ReadVec3(Vec3& out, std::string_view what) {
    for (int k = 0; k < 3; ++k) {
      s_.SkipSpace();
      if (s_.AtEnd()) return s_.ErrorHere(fmt::format("{} needs 3 numbers, found {}", what, k));
      Error error;
      if (!s_.Number(out[k], error)) {
        error.why = fmt::format("{} needs 3 numbers: {}", what, error.why);
        return error;
      }
    }
    return {};
  }

  Status ReadHierarchy() {
    const Token first = s_.Next();
    if (!EqualsNoCase(first.text, "HIERARCHY")) {
      return s_.ErrorAt(
          first.line, first.column,
          fmt::format("expected 'HIERARCHY' at the start, found {}", Quoted(first.text)));
    }
    const Token root = s_.Next();
    if (!EqualsNoCase(root.text, "ROOT")) {
      return s_.ErrorAt(
          root.line, root.column,
          fmt::format("expected 'ROOT' after HIERARCHY, found {}", Quoted(root.text)));
    }
    if (auto st = ReadJoint(-1, root); !st) return st;

    const Token next = s_.Next();
    if (EqualsNoCase(next.text, "MOTION")) return {};
    if (EqualsNoCase(next.text, "ROOT")) {
      return s_.ErrorAt(next.line, next.column, "a second ROOT is not supported");
    }
    if (next.text == "}") {
      return s_.ErrorAt(next.line, next.column, "unbalanced braces: '}' without a matching '{'");
    }
    return s_.ErrorAt(
        next.line, next.column,
        fmt::format("expected 'MOTION' after the hierarchy, found {}", Quoted(next.text)));
  }

  // Reads "NAME { OFFSET .. CHANNELS .. (JOINT ..)* (End Site {..})? }" after ROOT/JOINT, with an
  // explicit stack so that deep nesting cannot overflow the call stack.
  Status ReadJoint(int parent, const Token& keyword) {
    struct Open {
      int joint;    // -1 for an End Site block
      Token brace;  // where its '{' was, for unbalanced-brace errors
    };
    std::vector<Open> stack;
    auto begin_joint = [&](int parent_index, const Token& kw) -> Status {
      const Token name = s_.RestOfLineName();
      if (name.text.empty()) {
        return s_.ErrorAt(kw.line, kw.column, fmt::format("{} needs a joint name", kw.text));
      }
      if (static_cast<int>(joints_.size()) >= options_.max_joints) {
        return s_.ErrorAt(
            name.line, name.column,
            fmt::format("more than {} joints (the reader's limit)", options_.max_joints));
      }
      for (const RawJoint& j : joints_) {
        if (j.name == name.text) {
          return s_.ErrorAt(name.line, name.column,
                            fmt::format("duplicate joint name '{}'", name.text));
        }
      }
      const Token brace = s_.Next();
      if (brace.text != "{") {
        return s_.ErrorAt(
            brace.line, brace.column,
            fmt::format("expected '{{' after joint '{}', found {}", name.text, Quoted(brace.text)));
      }
      joints_.push_back(RawJoint{.name = std::string(name.text), .parent = parent_index});
      const int index = static_cast<int>(joints_.size()) - 1;
      stack.push_back({index, brace});
      if (auto st = Expect("OFFSET", fmt::format("in joint '{}'", name.text)); !st) return st;
      if (auto st = ReadVec3(joints_[index].offset, "OFFSET"); !st) return st;
      return ReadChannels(joints_[index]);
    };

    if (auto st = begin_joint(parent, keyword); !st) return st;
    while (!stack.empty()) {
      const Token t = s_.Next();
      const Open top = stack.back();
      if (t.text.empty()) {
        return s_.ErrorAt(t.line, t.column,
                          fmt::format("unbalanced braces: end of file before the '}}' closing the "
                                      "'{{' of line {}",
                                      top.brace.line));
      }
      if (t.text == "}") {
        stack.pop_back();
      } else if (top.joint < 0) {
        return s_.ErrorAt(t.line, t.column,
                          fmt::format("expected '}}' to close End Site, found {}", Quoted(t.text)));
      } else if (EqualsNoCase(t.text, "JOINT")) {
        if (auto st = begin_joint(top.joint, t); !st) return st;
      } else if (EqualsNoCase(t.text, "End")) {
        if (auto st = Expect("Site", "after 'End'"); !st) return st;
        if (auto st = ReadEndSite(joints_[top.joint]); !st) return st;
        stack.push_back({-1, last_brace_});
      } else if (EqualsNoCase(t.text, "MOTION")) {
        return s_.ErrorAt(t.line, t.column,
                          fmt::format("unbalanced braces: MOTION before the '}}' closing the '{{' "
                                      "of line {}",
                                      top.brace.line));
      } else {
        return s_.ErrorAt(t.line, t.column,
                          fmt::format("expected JOINT, End Site or '}}' in joint '{}', found {}",
                                      joints_[top.joint].name, Quoted(t.text)));
      }
    }
    return {};
  }

  Status ReadEndSite(RawJoint& joint) {
    const Token brace = s_.Next();
    if (brace.text != "{") {
      return s_.ErrorAt(brace.line, brace.column,
                        fmt::format("expected '{{' after End Site, found {}", Quoted(brace.text)));
    }
    last_brace_ = brace;
    if (joint.end_site) {
      return s_.ErrorAt(brace.line, brace.column,
                        fmt::format("joint '{}' has a second End Site", joint.name));
    }
    if (auto st = Expect("OFFSET", "in End Site"); !st) return st;
    Vec3 offset;
    if (auto st = ReadVec3(offset, "OFFSET"); !st) return st;
    joint.end_site = offset;
    return {};
  }

  Status ReadChannels(RawJoint& joint) {
    const Token kw = s_.Next();
    if (!EqualsNoCase(kw.text, "CHANNELS")) {
      return s_.ErrorAt(kw.line, kw.column,
                        fmt::format("expected 'CHANNELS' after the OFFSET of joint '{}', found {}",
                                    joint.name, Quoted(kw.text)));
    }
    const Token count_tok = s_.Next();
    int count = -1;
    const auto [ptr, ec] = std::from_chars(count_tok.text.data(),
                                           count_tok.text.data() + count_tok.text.size(), count);
    if (ec != std::errc() || ptr != count_tok.text.data() + count_tok.text.size() || count < 0 ||
        count > 6) {
      return s_.ErrorAt(
          count_tok.line, count_tok.column,
          fmt::format("CHANNELS needs a count from 0 to 6, found {}", Quoted(count_tok.text)));
    }
    int rotations = 0;
    bool seen_position[3] = {false, false, false};
    for (int k = 0; k < count; ++k) {
      const Token t = s_.Next();
      const auto channel = ParseChannel(t.text);
      if (!channel) {
        return s_.ErrorAt(t.line, t.column,
                          fmt::format("unknown channel name {} (CHANNELS {} lists {} so far)",
                                      Quoted(t.text), count, k));
      }
      if (anim::IsPositionChannel(*channel)) {
        bool& seen = seen_position[anim::ChannelAxis(*channel)];
        if (seen) {
          return s_.ErrorAt(t.line, t.column,
                            fmt::format("channel {} listed twice", anim::ChannelName(*channel)));
        }
        seen = true;
      } else if (++rotations > 3) {
        return s_.ErrorAt(t.line, t.column, "more than 3 rotation channels on one joint");
      }
      joint.channels.push_back(*channel);
    }
    num_channels_ += count;
    return {};
  }

  // Picks metres per file unit: the user's, or the unit that makes the capture about as tall as a
  // standing adult (1.7 m), compared in log space so every unit gets the same tolerance. The
  // height is the larger vertical extent of the rest pose and the first frame: some rigs' rest
  // poses do not stand (bones along X until the frames rotate them), and a capture may start
  // crouched, but rarely both.
  void ChooseScale(const std::vector<double>& first_frame) {
    anim::Skeleton probe;
    anim::Pose pose;
    for (std::size_t i = 0; i < joints_.size(); ++i) {
      const RawJoint& j = joints_[i];
      probe.names.push_back(j.name);
      probe.parents.push_back(j.parent);
      probe.rest_offsets.push_back(yup::ToWorldPosition(j.offset));
      probe.channels.push_back({});
      probe.end_sites.push_back(j.end_site ? std::optional<Vec3>(yup::ToWorldPosition(*j.end_site))
                                           : std::nullopt);
      pose.translations.push_back(yup::ToWorldPosition(plans_[i].Translation(first_frame)));
      pose.rotations.push_back(plans_[i].Rotation(first_frame));
    }
    const std::vector<Transform> world = anim::ForwardKinematics(probe, pose);
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    for (std::size_t i = 0; i < joints_.size(); ++i) {
      lo = std::min(lo, world[i].translation.z());
      hi = std::max(hi, world[i].translation.z());
      if (probe.end_sites[i]) {
        const double z = world[i].Apply(*probe.end_sites[i]).z();
        lo = std::min(lo, z);
        hi = std::max(hi, z);
      }
    }
    const double height = std::max(anim::RestHeight(probe), hi - lo);
    info_.rest_height_file_units = height;

    if (options_.scale) {
      info_.unit = LengthUnit::kCustom;
      info_.scale = *options_.scale;
      info_.scale_from_user = true;
      for (LengthUnit u :
           {LengthUnit::kMetres, LengthUnit::kCentimetres, LengthUnit::kInches, LengthUnit::kCmu}) {
        if (std::abs(LengthUnitScale(u) - *options_.scale) < 1e-12) info_.unit = u;
      }
      return;
    }
    if (!(height > 0)) {
      info_.unit = LengthUnit::kMetres;
      info_.scale = 1.0;
      info_.warnings.push_back("the skeleton has no height; assumed metres (use --scale to set)");
      return;
    }
    double best_error = std::numeric_limits<double>::infinity();
    for (LengthUnit u :
         {LengthUnit::kMetres, LengthUnit::kCentimetres, LengthUnit::kInches, LengthUnit::kCmu}) {
      const double error = std::abs(std::log(height * LengthUnitScale(u) / 1.7));
      if (error < best_error) {
        best_error = error;
        info_.unit = u;
        info_.scale = LengthUnitScale(u);
      }
    }
    const double metres = height * info_.scale;
    if (metres < 0.5 || metres > 3.0) {
      info_.warnings.push_back(
          fmt::format("the character would be {:.2f} m tall in {}; the unit is a guess (use "
                      "--scale)",
                      metres, LengthUnitName(info_.unit)));
    }
  }

  Status ReadMotionHeader() {
    // "Frames:" or "Frames :"
    Token t = s_.Next();
    if (!(EqualsNoCase(t.text, "Frames:") || EqualsNoCase(t.text, "Frames"))) {
      return s_.ErrorAt(t.line, t.column,
                        fmt::format("expected 'Frames:' after MOTION, found {}", Quoted(t.text)));
    }
    if (EqualsNoCase(t.text, "Frames")) {
      if (auto st = Expect(":", "after 'Frames'"); !st) return st;
    }
    frames_line_ = t.line;
    const Token n = s_.Next();
    long long frames = -1;
    const auto [ptr, ec] = std::from_chars(n.text.data(), n.text.data() + n.text.size(), frames);
    if (ec == std::errc::result_out_of_range ||
        (ec == std::errc() && frames > options_.max_frames)) {
      return s_.ErrorAt(n.line, n.column,
                        fmt::format("frame count {} is over the limit of {}", n.text.substr(0, 40),
                                    options_.max_frames));
    }
    if (ec != std::errc() || ptr != n.text.data() + n.text.size() || frames < 1) {
      return s_.ErrorAt(
          n.line, n.column,
          fmt::format("'Frames:' needs a whole number of at least 1, found {}", Quoted(n.text)));
    }
    declared_frames_ = static_cast<int>(frames);

    // "Frame Time:" with any spacing: "Frame Time:", "Frame Time :", "FrameTime:"
    t = s_.Next();
    if (EqualsNoCase(t.text, "Frame")) {
      const Token time = s_.Next();
      if (EqualsNoCase(time.text, "Time")) {
        if (auto st = Expect(":", "after 'Frame Time'"); !st) return st;
      } else if (!EqualsNoCase(time.text, "Time:")) {
        return s_.ErrorAt(
            time.line, time.column,
            fmt::format("expected 'Time:' after 'Frame', found {}", Quoted(time.text)));
      }
    } else if (!EqualsNoCase(t.text, "FrameTime:")) {
      return s_.ErrorAt(
          t.line, t.column,
          fmt::format("expected 'Frame Time:' after the frame count, found {}", Quoted(t.text)));
    }
    s_.SkipSpace();
    double frame_time = 0;
    Error error;
    const int line = s_.line();
    const int column = s_.column();
    if (s_.AtEnd()) return s_.ErrorHere("'Frame Time:' needs a number, found end of file");
    if (!s_.Number(frame_time, error)) {
      error.why = "'Frame Time:' " + error.why;
      return error;
    }
    // a microsecond at least: 1 / frame_time must be a finite frame rate
    if (!(frame_time >= 1e-6) || frame_time > 3600) {
      return s_.ErrorAt(
          line, column,
          fmt::format("'Frame Time:' must be between 1e-06 and 3600 s, found {}", frame_time));
    }
    info_.frame_time = frame_time;
    s_.SkipBlanks();
    if (!s_.AtLineEnd()) return s_.ErrorHere("unexpected text after the frame time");
    s_.NewLine();

    // every value needs a digit and a separator: refuse counts the file could not hold before
    // allocating anything for them
    if (num_channels_ > 0) {
      const double needed = 2.0 * num_channels_ * static_cast<double>(declared_frames_) - 1.0;
      if (needed > static_cast<double>(s_.remaining())) {
        return s_.ErrorAt(frames_line_, 0,
                          fmt::format("'Frames: {}' with {} channels needs at least {:.0f} more "
                                      "bytes, but the file has only {}",
                                      declared_frames_, num_channels_, needed, s_.remaining()));
      }
    }
    return {};
  }

  Status ReadFrames() {
    BuildPlans();
    anim::Motion& motion = clip_.motion;
    motion.frame_rate = 1.0 / info_.frame_time;
    const std::size_t nj = joints_.size();
    const std::size_t reserve = std::min<std::size_t>(declared_frames_, 1u << 16) * nj;
    motion.translations.reserve(reserve);
    motion.rotations.reserve(reserve);

    std::vector<double> values(num_channels_);
    int frames = 0;
    while (frames < declared_frames_) {
      // skip blank lines between frames
      s_.SkipBlanks();
      while (!s_.AtEnd() && s_.AtLineEnd()) {
        s_.NewLine();
        s_.SkipBlanks();
      }
      if (s_.AtEnd()) {
        return s_.ErrorHere(
            fmt::format("file ends after {} frame lines, but 'Frames:' (line {}) "
                        "says {}",
                        frames, frames_line_, declared_frames_));
      }
      const int line = s_.line();
      int count = 0;
      while (!s_.AtLineEnd()) {
        if (count == num_channels_) {
          return s_.ErrorHere(
              fmt::format("frame line has more than the {} values the "
                          "hierarchy's channels need",
                          num_channels_));
        }
        if (!s_.Number(values[count], number_error_)) return number_error_;
        ++count;
        s_.SkipBlanks();
      }
      if (count != num_channels_) {
        return s_.ErrorAt(line, s_.column(),
                          fmt::format("frame line has {} values, but the hierarchy's channels "
                                      "need {}",
                                      count, num_channels_));
      }
      s_.NewLine();
      if (frames == 0) {
        ChooseScale(values);
        BuildSkeleton();
      }
      AppendFrame(values);
      ++frames;
    }
    motion.num_frames = frames;

    // anything after the declared frames is kept out, but the user should know
    s_.SkipSpace();
    if (!s_.AtEnd()) {
      info_.warnings.push_back(
          fmt::format("text after the {} frames that 'Frames:' declares was ignored (from line {})",
                      frames, s_.line()));
    }
    clip_.info = info_;
    return {};
  }

  void BuildSkeleton() {
    anim::Skeleton& sk = clip_.motion.skeleton;
    const double scale = info_.scale;
    for (const RawJoint& j : joints_) {
      sk.names.push_back(j.name);
      sk.parents.push_back(j.parent);
      sk.rest_offsets.push_back(yup::ToWorldPosition(j.offset) * scale);
      sk.channels.push_back(j.channels);
      sk.end_sites.push_back(j.end_site
                                 ? std::optional<Vec3>(yup::ToWorldPosition(*j.end_site) * scale)
                                 : std::nullopt);
    }
  }

  // One precomputed plan per joint: which value feeds which file axis or world rotation.
  void BuildPlans() {
    plans_.resize(joints_.size());
    int index = 0;
    for (std::size_t i = 0; i < joints_.size(); ++i) {
      JointPlan& plan = plans_[i];
      plan.offset_file = joints_[i].offset;
      plan.is_root = joints_[i].parent < 0;
      for (anim::Channel c : joints_[i].channels) {
        if (anim::IsPositionChannel(c)) {
          plan.positions.push_back({index, anim::ChannelAxis(c)});
        } else {
          plan.rotations.push_back({index, anim::ChannelAxis(c)});
        }
        ++index;
      }
    }
  }

  void AppendFrame(const std::vector<double>& values) {
    anim::Motion& motion = clip_.motion;
    for (const JointPlan& plan : plans_) {
      motion.translations.push_back(yup::ToWorldPosition(plan.Translation(values)) * info_.scale);
      motion.rotations.push_back(plan.Rotation(values));
    }
  }

  struct JointPlan {
    struct Slot {
      int value;  // index in the frame line
      int axis;   // file axis, 0 = X
    };
    Vec3 offset_file = Vec3::Zero();
    bool is_root = false;
    std::vector<Slot> positions;
    std::vector<Slot> rotations;

    // Local translation in file units and axes: root positions add to the offset, other
    // joints' replace it (see bvh.h).
    Vec3 Translation(const std::vector<double>& values) const {
      Vec3 p = offset_file;
      for (const auto& [value, axis] : positions) {
        p[axis] = is_root ? offset_file[axis] + values[value] : values[value];
      }
      return p;
    }
    // Local rotation in the world convention: the channels' axis rotations in file order.
    Quat Rotation(const std::vector<double>& values) const {
      constexpr double kDegToRad = kPi / 180.0;
      Quat q = Quat::Identity();
      for (const auto& [value, axis] : rotations) {
        q = q * yup::ToWorldAxisRotation(axis, values[value] * kDegToRad);
      }
      return q;
    }
  };

  Scanner s_;
  const BvhReadOptions& options_;
  std::vector<RawJoint> joints_;
  std::vector<JointPlan> plans_;
  int num_channels_ = 0;
  int declared_frames_ = 0;
  int frames_line_ = 0;
  Token last_brace_;
  Error number_error_;  // reused, so the hot loop does not construct an Error per value
  BvhInfo info_;
  BvhClip clip_;
};

}  // namespace

std::string_view LengthUnitName(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::kMetres:
      return "metres";
    case LengthUnit::kCentimetres:
      return "centimetres";
    case LengthUnit::kInches:
      return "inches";
    case LengthUnit::kCmu:
      return "cmu";
    case LengthUnit::kCustom:
      return "custom";
  }
  return "?";
}

double LengthUnitScale(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::kMetres:
      return 1.0;
    case LengthUnit::kCentimetres:
      return 0.01;
    case LengthUnit::kInches:
      return 0.0254;
    case LengthUnit::kCmu:
      return 0.0254 / 0.45;
    case LengthUnit::kCustom:
      return 0.0;
  }
  return 0.0;
}

Result<BvhClip> ParseBvh(std::string_view text, std::string_view source_name,
                         const BvhReadOptions& options) {
  if (options.scale && !(*options.scale > 0 && std::isfinite(*options.scale))) {
    return Error{
        std::string(kWhat), std::string(source_name),
        fmt::format("scale must be a positive number of metres per unit, got {}", *options.scale)};
  }
  if (text.size() > options.max_file_bytes) {
    return Error{
        std::string(kWhat), std::string(source_name),
        fmt::format("{} bytes is over the limit of {} bytes", text.size(), options.max_file_bytes)};
  }
  if (text.find('\0') != std::string_view::npos) {
    // a NUL byte means a binary file; say so rather than reporting a confusing token
    const std::size_t at = text.find('\0');
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
    return MakeFileError(std::string(kWhat), std::string(source_name), line, 0,
                         "file contains a NUL byte: not a text BVH file");
  }
  Reader reader(text, source_name, options);
  return reader.Read();
}

Result<BvhClip> ReadBvh(const std::filesystem::path& path, const BvhReadOptions& options) {
  auto bytes = ReadFile(path, options.max_file_bytes);
  if (!bytes) {
    Error e = bytes.error();
    e.what = std::string(kWhat);
    return e;
  }
  return ParseBvh(*bytes, path.string(), options);
}

}  // namespace tandem::io
