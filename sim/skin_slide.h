#pragma once
// Reference markers on skin that slides (realistic actor): the frontalis and corrugator pull the
// skin under forehead references with brow raises, lowerings and squeezes, and the tragus moves a
// little with the jaw (the condyle translates forward as the mouth opens). References on the
// forehead are those with neutral y above the eyes' level (y > 25 mm); ear references sit
// laterally (|x| > 50 mm) at eye level or below; any other reference stays rigid.
#include <vector>

#include <Eigen/Core>

#include "core/marker_layout.h"
#include "sim/actor_realistic.h"

namespace facecap::sim {

enum class ReferenceSkin { kRigid, kForeheadLeft, kForeheadRight, kEar };

// One entry per reference marker of the layout (in layout order).
struct SlidingReference {
  int marker = -1;
  ReferenceSkin skin = ReferenceSkin::kRigid;
};
std::vector<SlidingReference> SlidingReferences(const core::MarkerLayout& layout);

// Head-frame displacement (mm) of the skin under one reference for one frame's actions:
//   forehead: Δy = raise·r⁺ − lower·r⁻ with r the side's mean of inner and outer brow action
//             (r⁺ = max(r, 0), r⁻ = max(−r, 0)); Δx = squeeze · the side's brow squeeze towards
//             the midline; Δz = 0.1 · Δy (the skin bunches forward as it rises);
//   ear:      Δz = ear_slide_jaw · jaw_open (forward), Δy = −½ · that;
// all × the actor's scale.
Eigen::Vector3d ReferenceSlide(ReferenceSkin skin, const double* actions, const RealisticActorOptions& options,
                               double scale);

}  // namespace facecap::sim
