#include "core/annotation.h"

namespace facecap::core {

const LabelTier* Annotation::FindTier(const std::string& name) const {
  for (const auto& tier : tiers)
    if (tier.name == name) return &tier;
  return nullptr;
}

LabelTier* Annotation::FindTier(const std::string& name) {
  for (auto& tier : tiers)
    if (tier.name == name) return &tier;
  return nullptr;
}

const char* ToString(TierKind kind) { return kind == TierKind::kInterval ? "interval" : "point"; }

}  // namespace facecap::core
