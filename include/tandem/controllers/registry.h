// Controllers created by type name, as a scene file names them (§2.1: any controller that answers
// the supervisor's queries may join a pool). A type's factory turns one controller definition
// into the pool entries it brings: "clip" brings a kinematic clip controller and the dynamic
// tracking controller that follows through for it (named "<name>.tracking"); "motion" the same
// pair on the character's own motion or live performer (controllers/motion_controller.h);
// "protective" the protective fall controller (controllers/protective.h); "reflex" the reflex that
// raises the arms against an object flying at the head (controllers/reflex.h); "balance" the
// stand controller that holds a stance under the support rule (controllers/stand.h).
//
// Usage:
//   const ControllerRegistry registry = DefaultControllerRegistry();
//   auto entries = registry.Create(config, body);   // Result<std::vector<PoolEntry>>
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "tandem/anim/motion.h"
#include "tandem/control/kd_controller.h"
#include "tandem/controllers/controller.h"
#include "tandem/controllers/pose_features.h"
#include "tandem/core/error.h"

namespace tandem::controllers {

// One controller of a pool as a scene defines it (docs/scene-format.md, [[character.controllers]]).
struct ControllerConfig {
  std::string name;
  std::string type = "clip";
  std::string where;  // the definition's place in the scene file, for errors
  // clip: its clips on the character's skeleton, on their floor
  std::vector<anim::Motion> clips;
  bool loop = false;
  double threshold = 0.2;        // [rad] Eq. 1's bidding threshold
  double contact_threshold = 0;  // [rad] (ClipControllerSpec)
  SimilarityWeights weights = DefaultSimilarityWeights();
  std::vector<std::string> passive;
  // its tracking controller
  control::KdParams kd;
  double settle_time = 1.0;    // [s] protective: how long it lies at rest before it succeeds
  double settle_error = 0.05;  // [m]
  bool reach = true;           // protective: the arms reach and the head is held (false: limp)
  double horizon = 0.6;        // [s] reflex: how far ahead objects' paths are looked at
  double margin = 0.3;         // [m] reflex: closest approach to the head that is a threat
};

// Pool entries of one definition; follow_through indices are within the returned list.
using ControllerFactory =
    std::function<Result<std::vector<PoolEntry>>(const ControllerConfig&, const anim::BodyModel&)>;

class ControllerRegistry {
 public:
  void Add(std::string type, ControllerFactory factory);
  // Fails for an unknown type (naming the known ones) or what its factory refuses. `body` must
  // outlive the controllers.
  Result<std::vector<PoolEntry>> Create(const ControllerConfig& config,
                                        const anim::BodyModel& body) const;
  std::vector<std::string> types() const;

 private:
  std::map<std::string, ControllerFactory> factories_;
};

// The registry with every controller type Tandem has: "balance", "clip", "motion", "protective",
// "reflex".
ControllerRegistry DefaultControllerRegistry();

}  // namespace tandem::controllers
