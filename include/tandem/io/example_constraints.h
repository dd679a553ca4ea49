// The stored constraints of an example clip (paper 1, section 3: pose repair "satisfies the
// environment constraints" of the example, e.g. a hand on a bar, a planted foot). They are part
// of the example's description in TOML: [[action.constraint]] in ACTIONS.toml, or
// [[character.ls.constraint]] in a scene file. docs/ls-control.md has the keys.
//
//   [[action.constraint]]
//   effector = "hand_l"       # hand_l, hand_r, foot_l, foot_r or head
//   start = 6.0               # [s] clip time the constraint holds from (default: the action's)
//   end = 7.5                 # [s] ... until (default: the action's end)
//   # or phase = [0.2, 0.8]   # the share of the action part it holds over, instead of start/end
//   target = [0, 0, 2.3]      # [m] a world point (a bar), or "example": the example's own
//                             # effector position at that instant (default)
#pragma once

#include <optional>
#include <string>

#include "tandem/anim/body_model.h"
#include "tandem/core/math.h"

namespace tandem::io {

struct ExampleConstraint {
  anim::Segment effector = anim::Segment::kHandLeft;  // a hand, a foot or the head
  std::optional<double> start;                        // [s] clip time, >= 0
  std::optional<double> end;                          // [s] clip time, > start
  std::optional<double> phase_begin;                  // [0, 1] of the action part (with
  std::optional<double> phase_end;                    //   phase = [a, b]; a < b)
  std::optional<Vec3> target_w;  // [m] world point; unset: the example's own effector position
  std::string where;             // "file:line:column" of the table, for later errors
};

}  // namespace tandem::io
