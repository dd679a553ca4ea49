#include "tandem/controllers/registry.h"

#include <fmt/format.h>

#include "tandem/controllers/clip_controller.h"
#include "tandem/controllers/motion_controller.h"
#include "tandem/controllers/protective.h"
#include "tandem/controllers/reflex.h"
#include "tandem/controllers/stand.h"

namespace tandem::controllers {

void ControllerRegistry::Add(std::string type, ControllerFactory factory) {
  factories_[std::move(type)] = std::move(factory);
}

Result<std::vector<PoolEntry>> ControllerRegistry::Create(const ControllerConfig& config,
                                                          const anim::BodyModel& body) const {
  const auto it = factories_.find(config.type);
  if (it == factories_.end()) {
    std::string known;
    for (const auto& [type, factory] : factories_) known += (known.empty() ? "" : ", ") + type;
    return Error{"cannot create the controller", config.where,
                 fmt::format("unknown controller type '{}' (known: {})", config.type, known)};
  }
  return it->second(config, body);
}

std::vector<std::string> ControllerRegistry::types() const {
  std::vector<std::string> out;
  for (const auto& [type, factory] : factories_) out.push_back(type);
  return out;
}

namespace {

// Eq. 1's thresholds of a clip or motion controller.
Status CheckThresholds(const ControllerConfig& config) {
  if (!(config.threshold >= 0) || !(config.contact_threshold >= 0)) {
    return Error{"cannot create the controller", config.where, "thresholds must be >= 0"};
  }
  return {};
}

Result<std::vector<PoolEntry>> CreateClip(const ControllerConfig& config,
                                          const anim::BodyModel& body) {
  if (Status s = CheckThresholds(config); !s) return s.error();
  auto library =
      ClipLibrary::Create(body, config.clips, {.loop = config.loop, .weights = config.weights});
  if (!library) {
    Error e = library.error();
    e.where = config.where;
    return e;
  }
  std::vector<PoolEntry> out;
  out.push_back({std::make_unique<ClipController>(
                     config.name, *library,
                     ClipControllerSpec{.threshold = config.threshold,
                                        .contact_threshold = config.contact_threshold,
                                        .passive = config.passive}),
                 1});
  out.push_back(
      {std::make_unique<TrackingController>(config.name + ".tracking", *library,
                                            TrackingSpec{.kd = config.kd,
                                                         .settle_time = config.settle_time,
                                                         .settle_error = config.settle_error}),
       -1});
  return out;
}

Result<std::vector<PoolEntry>> CreateMotion(const ControllerConfig& config,
                                            const anim::BodyModel& body) {
  if (Status s = CheckThresholds(config); !s) return s.error();
  if (!config.clips.empty()) {
    return Error{"cannot create the controller", config.where,
                 "a motion controller plays the character's own motion: it takes no clips"};
  }
  std::vector<PoolEntry> out;
  out.push_back({std::make_unique<MotionController>(
                     config.name, body,
                     MotionControllerSpec{.clip = {.threshold = config.threshold,
                                                   .contact_threshold = config.contact_threshold,
                                                   .passive = config.passive},
                                          .weights = config.weights}),
                 1});
  out.push_back({std::make_unique<MotionTrackingController>(
                     config.name + ".tracking", TrackingSpec{.kd = config.kd,
                                                             .settle_time = config.settle_time,
                                                             .settle_error = config.settle_error}),
                 -1});
  return out;
}

Result<std::vector<PoolEntry>> CreateProtective(const ControllerConfig& config,
                                                const anim::BodyModel& body) {
  std::vector<PoolEntry> out;
  out.push_back(
      {std::make_unique<ProtectiveController>(
           config.name, body,
           ProtectiveSpec{.kd = config.kd, .rest_time = config.settle_time, .reach = config.reach}),
       -1});
  return out;
}

Result<std::vector<PoolEntry>> CreateReflex(const ControllerConfig& config,
                                            const anim::BodyModel& body) {
  if (!(config.horizon > 0) || !(config.margin >= 0)) {
    return Error{"cannot create the controller", config.where,
                 "a reflex needs horizon > 0 s and margin >= 0 m"};
  }
  if (body.segment_to_body[static_cast<int>(anim::Segment::kHead)] < 0) {
    return Error{"cannot create the controller", config.where,
                 "a reflex guards the head, and the character's body model has none"};
  }
  std::vector<PoolEntry> out;
  out.push_back({std::make_unique<ReflexController>(config.name, body,
                                                    ReflexSpec{.horizon = config.horizon,
                                                               .margin = config.margin,
                                                               .settle_time = config.settle_time,
                                                               .kd = config.kd}),
                 -1});
  return out;
}

Result<std::vector<PoolEntry>> CreateBalance(const ControllerConfig& config,
                                             const anim::BodyModel& body) {
  if (!(config.threshold >= 0)) {
    return Error{"cannot create the controller", config.where, "threshold must be >= 0"};
  }
  std::vector<PoolEntry> out;
  out.push_back({std::make_unique<StandController>(config.name, body,
                                                   StandSpec{.kd = config.kd,
                                                             .score = config.threshold,
                                                             .settle_time = config.settle_time}),
                 -1});
  return out;
}

}  // namespace

ControllerRegistry DefaultControllerRegistry() {
  ControllerRegistry registry;
  registry.Add("balance", CreateBalance);
  registry.Add("clip", CreateClip);
  registry.Add("motion", CreateMotion);
  registry.Add("protective", CreateProtective);
  registry.Add("reflex", CreateReflex);
  return registry;
}

}  // namespace tandem::controllers
