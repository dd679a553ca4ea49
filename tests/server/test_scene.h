// The server tests' scene: the project's own walking clip (examples/walk_wave.bvh) as one or two
// KD characters, loaded once per process.
#pragma once

#include <gtest/gtest.h>

#include "mocap_data.h"
#include "tandem/control/simulation.h"
#include "tandem/io/bvh.h"

namespace tandem::testing {

inline const anim::Motion& WalkClip() {
  static const anim::Motion clip = [] {
    auto read = io::ReadBvh(SourceDir() / "examples" / "walk_wave.bvh");
    if (!read) ADD_FAILURE() << read.error().message();
    return read ? read->motion : anim::Motion{};
  }();
  return clip;
}

// `n` characters named actor, other, ... 3 m apart along y.
inline control::SimulationSpec WalkSpec(int n = 1) {
  control::SimulationSpec spec;
  const char* names[] = {"actor", "other", "third", "fourth"};
  for (int i = 0; i < n; ++i) {
    auto setup = control::PrepareCharacter(names[i], WalkClip(), {}, 0, Vec3(0, 3.0 * i, 0));
    if (!setup) ADD_FAILURE() << setup.error().message();
    setup->loop = true;
    spec.characters.push_back(std::move(*setup));
  }
  return spec;
}

}  // namespace tandem::testing
