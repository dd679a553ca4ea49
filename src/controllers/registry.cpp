#include "tandem/controllers/registry.h"

#include <fmt/format.h>

#include "tandem/controllers/clip_controller.h"
#include "tandem/controllers/protective.h"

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

Result<std::vector<PoolEntry>> CreateClip(const ControllerConfig& config,
                                          const anim::BodyModel& body) {
  if (!(config.threshold >= 0) || !(config.contact_threshold >= 0)) {
    return Error{"cannot create the controller", config.where, "thresholds must be >= 0"};
  }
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

Result<std::vector<PoolEntry>> CreateProtective(const ControllerConfig& config,
                                                const anim::BodyModel& body) {
  std::vector<PoolEntry> out;
  out.push_back(
      {std::make_unique<ProtectiveController>(
           config.name, body, ProtectiveSpec{.kd = config.kd, .rest_time = config.settle_time, .reach = config.reach}),
       -1});
  return out;
}

}  // namespace

ControllerRegistry DefaultControllerRegistry() {
  ControllerRegistry registry;
  registry.Add("clip", CreateClip);
  registry.Add("protective", CreateProtective);
  return registry;
}

}  // namespace tandem::controllers
