#include "sim/skin_slide.h"

#include <algorithm>
#include <cmath>

namespace facecap::sim {

std::vector<SlidingReference> SlidingReferences(const core::MarkerLayout& layout) {
  std::vector<SlidingReference> references;
  for (int m = 0; m < layout.size(); ++m) {
    const auto& marker = layout.markers[static_cast<std::size_t>(m)];
    if (marker.role != core::MarkerRole::kReference || !marker.neutral_mm) continue;
    const Eigen::Vector3d& p = *marker.neutral_mm;
    SlidingReference reference{m, ReferenceSkin::kRigid};
    if (p.y() > 25.0) reference.skin = p.x() >= 0 ? ReferenceSkin::kForeheadLeft : ReferenceSkin::kForeheadRight;
    else if (std::abs(p.x()) > 50.0) reference.skin = ReferenceSkin::kEar;
    references.push_back(reference);
  }
  return references;
}

Eigen::Vector3d ReferenceSlide(ReferenceSkin skin, const double* actions, const RealisticActorOptions& options,
                               double scale) {
  Eigen::Vector3d slide = Eigen::Vector3d::Zero();
  if (skin == ReferenceSkin::kForeheadLeft || skin == ReferenceSkin::kForeheadRight) {
    const bool left = skin == ReferenceSkin::kForeheadLeft;
    const double raise = 0.5 * (actions[left ? kActBrowInnerLeft : kActBrowInnerRight] +
                                actions[left ? kActBrowOuterLeft : kActBrowOuterRight]);
    const double squeeze = actions[left ? kActBrowSqueezeLeft : kActBrowSqueezeRight];
    slide.y() = options.forehead_slide_raise * std::max(raise, 0.0) - options.forehead_slide_lower * std::max(-raise, 0.0);
    slide.x() = (left ? -1.0 : 1.0) * options.forehead_slide_squeeze * squeeze;
    slide.z() = 0.1 * slide.y();
  } else if (skin == ReferenceSkin::kEar) {
    slide.z() = options.ear_slide_jaw * actions[kActJawOpen];
    slide.y() = -0.5 * slide.z();
  }
  return scale * slide;
}

}  // namespace facecap::sim
