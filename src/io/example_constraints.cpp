#include <fmt/format.h>

#include <cmath>

#include "internal/example_constraints_toml.h"

namespace tandem::io::internal {
namespace {

constexpr anim::Segment kEffectors[] = {anim::Segment::kHandLeft, anim::Segment::kHandRight,
                                        anim::Segment::kFootLeft, anim::Segment::kFootRight,
                                        anim::Segment::kHead};
constexpr std::string_view kKeys = "effector, start, end, phase, target";

}  // namespace

Result<std::vector<ExampleConstraint>> ReadExampleConstraints(const toml::node& node,
                                                              const std::string& path,
                                                              const std::string& what,
                                                              const std::string& file) {
  const auto at = [&](const toml::node& n, std::string why) {
    return MakeFileError(what, file, static_cast<int>(n.source().begin.line),
                         static_cast<int>(n.source().begin.column), std::move(why));
  };
  const auto number = [&](const toml::node& n, const std::string& p) -> Result<double> {
    double v = 0;
    if (const auto* i = n.as_integer()) {
      v = static_cast<double>(i->get());
    } else if (const auto* f = n.as_floating_point()) {
      v = f->get();
    } else {
      return at(n, fmt::format("{} must be a number", p));
    }
    if (!std::isfinite(v)) return at(n, fmt::format("{} must be finite, got {}", p, v));
    return v;
  };
  const toml::array* array = node.as_array();
  if (!array || !array->is_array_of_tables()) {
    return at(node, fmt::format("{0} must be an array of tables (write [[{0}]] sections)", path));
  }
  std::vector<ExampleConstraint> out;
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::table& table = *array->get(i)->as_table();
    const std::string p = fmt::format("{}[{}]", path, i);
    ExampleConstraint c;
    c.where = FilePlace(file, static_cast<int>(table.source().begin.line),
                        static_cast<int>(table.source().begin.column));
    for (const auto& [k, v] : table) {
      const std::string_view key = k.str();
      if (key != "effector" && key != "start" && key != "end" && key != "phase" &&
          key != "target") {
        return MakeFileError(what, file, static_cast<int>(k.source().begin.line),
                             static_cast<int>(k.source().begin.column),
                             fmt::format("unknown key '{}' in {} (known: {})", key, p, kKeys));
      }
    }
    // effector: which end of the body the constraint holds
    const toml::node* effector = table.get("effector");
    if (!effector) {
      return at(table,
                fmt::format("{}.effector is missing (hand_l, hand_r, foot_l, foot_r, head)", p));
    }
    const auto segment =
        effector->is_string() ? anim::SegmentFromName(effector->as_string()->get()) : std::nullopt;
    bool is_effector = false;
    for (anim::Segment e : kEffectors) is_effector = is_effector || (segment && *segment == e);
    if (!is_effector) {
      return at(*effector,
                fmt::format("{}.effector must be one of hand_l, hand_r, foot_l, foot_r, head", p));
    }
    c.effector = *segment;
    // when: clip times or a phase range, not both
    for (const char* key : {"start", "end"}) {
      const toml::node* n = table.get(key);
      if (!n) continue;
      auto v = number(*n, fmt::format("{}.{}", p, key));
      if (!v) return v.error();
      if (*v < 0) return at(*n, fmt::format("{}.{} must be >= 0 s, got {}", p, key, *v));
      (std::string_view(key) == "start" ? c.start : c.end) = *v;
    }
    if (c.start && c.end && !(*c.end > *c.start)) {
      return at(*table.get("end"),
                fmt::format("{}.end ({} s) must be after start ({} s)", p, *c.end, *c.start));
    }
    if (const toml::node* n = table.get("phase")) {
      if (c.start || c.end) {
        return at(*n, fmt::format("{} has both phase and start/end: give one of them", p));
      }
      const toml::array* range = n->as_array();
      if (!range || range->size() != 2) {
        return at(*n,
                  fmt::format("{}.phase must be an array of 2 numbers [begin, end] in [0, 1]", p));
      }
      auto a = number(*range->get(0), p + ".phase[0]");
      if (!a) return a.error();
      auto b = number(*range->get(1), p + ".phase[1]");
      if (!b) return b.error();
      if (!(*a >= 0 && *b <= 1 && *a < *b)) {
        return at(*n, fmt::format("{}.phase must be [begin, end] with 0 <= begin < end <= 1, got "
                                  "[{}, {}]",
                                  p, *a, *b));
      }
      c.phase_begin = *a;
      c.phase_end = *b;
    }
    // where: a world point, or the example's own effector position
    if (const toml::node* n = table.get("target")) {
      if (const auto* s = n->as_string()) {
        if (s->get() != "example") {
          return at(*n, fmt::format("{}.target must be \"example\" or a world point [x, y, z] "
                                    "[m], got '{}'",
                                    p, s->get()));
        }
      } else if (const toml::array* xyz = n->as_array(); xyz && xyz->size() == 3) {
        Vec3 v;
        for (int k = 0; k < 3; ++k) {
          auto value = number(*xyz->get(k), fmt::format("{}.target[{}]", p, k));
          if (!value) return value.error();
          v[k] = *value;
        }
        c.target_w = v;
      } else {
        return at(*n,
                  fmt::format("{}.target must be \"example\" or a world point [x, y, z] [m]", p));
      }
    }
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace tandem::io::internal
