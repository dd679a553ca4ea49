#include <fmt/format.h>

#include "internal/example_constraints_toml.h"

namespace tandem::io::internal {
namespace {

constexpr anim::Segment kEffectors[] = {anim::Segment::kHandLeft, anim::Segment::kHandRight,
                                        anim::Segment::kFootLeft, anim::Segment::kFootRight,
                                        anim::Segment::kHead};
constexpr std::string_view kKeys[] = {"effector", "start", "end", "phase", "target"};

}  // namespace

Result<std::vector<ExampleConstraint>> ReadExampleConstraints(const toml::node& node,
                                                              const std::string& path,
                                                              const Locator& locator) {
  const toml::array* array = node.as_array();
  if (!array || !array->is_array_of_tables()) {
    return locator.At(node.source(),
                      fmt::format("{0} must be an array of tables (write [[{0}]] sections)", path));
  }
  std::vector<ExampleConstraint> out;
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::table& table = *array->get(i)->as_table();
    const TableReader t(locator, table, fmt::format("{}[{}]", path, i));
    if (Status s = t.CheckKeys(kKeys); !s) return s.error();
    ExampleConstraint c;
    c.where = FilePlace(locator.file(), static_cast<int>(table.source().begin.line),
                        static_cast<int>(table.source().begin.column));
    // effector: which end of the body the constraint holds
    const toml::node* effector = t.Find("effector");
    if (!effector) {
      return t.AtTable(fmt::format("{} is missing (hand_l, hand_r, foot_l, foot_r, head)",
                                   t.PathOf("effector")));
    }
    const auto segment =
        effector->is_string() ? anim::SegmentFromName(effector->as_string()->get()) : std::nullopt;
    bool is_effector = false;
    for (anim::Segment e : kEffectors) is_effector = is_effector || (segment && *segment == e);
    if (!is_effector) {
      return t.At(*effector, fmt::format("{} must be one of hand_l, hand_r, foot_l, foot_r, head",
                                         t.PathOf("effector")));
    }
    c.effector = *segment;
    // when: clip times or a phase range, not both
    if (Status s = t.Number("start", kNonNegative, &c.start); !s) return s.error();
    if (Status s = t.Number("end", kNonNegative, &c.end); !s) return s.error();
    if (c.start && c.end && !(*c.end > *c.start)) {
      return t.At(*t.Find("end"), fmt::format("{} ({} s) must be after start ({} s)",
                                              t.PathOf("end"), *c.end, *c.start));
    }
    if (const toml::node* n = t.Find("phase")) {
      if (c.start || c.end) {
        return t.At(*n, fmt::format("{} has both phase and start/end: give one of them", t.path()));
      }
      const toml::array* range = n->as_array();
      if (!range || range->size() != 2) {
        return t.At(*n, fmt::format("{} must be an array of 2 numbers [begin, end] in [0, 1]",
                                    t.PathOf("phase")));
      }
      auto a = t.NumberOf(*range->get(0), t.PathOf("phase") + "[0]", kUnit);
      if (!a) return a.error();
      auto b = t.NumberOf(*range->get(1), t.PathOf("phase") + "[1]", kUnit);
      if (!b) return b.error();
      if (!(*a < *b)) {
        return t.At(*n, fmt::format("{} must be [begin, end] with begin < end, got [{}, {}]",
                                    t.PathOf("phase"), *a, *b));
      }
      c.phase_begin = *a;
      c.phase_end = *b;
    }
    // where: a world point, or the example's own effector position
    if (const toml::node* n = t.Find("target")) {
      if (const auto* s = n->as_string()) {
        if (s->get() != "example") {
          return t.At(*n, fmt::format("{} must be \"example\" or a world point [x, y, z] [m], "
                                      "got '{}'",
                                      t.PathOf("target"), s->get()));
        }
      } else if (!n->is_array()) {
        return t.At(*n, fmt::format("{} must be \"example\" or a world point [x, y, z] [m], got {}",
                                    t.PathOf("target"), TypeName(*n)));
      } else if (Status v = t.Vector("target", kAnyNumber, &c.target_w); !v) {
        return v.error();
      }
    }
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace tandem::io::internal
