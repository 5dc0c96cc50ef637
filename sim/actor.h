#pragma once
// The simulated actor: the session's marker layout placed on one particular face. Size,
// proportions and marker placement vary with the seed; the FAPU follow from the resulting
// neutral geometry.
#include <random>

#include "core/marker_layout.h"
#include "core/mpeg4/fapu.h"

namespace facecap::sim {

struct ActorOptions {
  double size_spread = 0.06;        // global scale drawn from 1 ± size_spread
  double proportion_spread = 0.04;  // per-axis scale on top of it, 1 ± proportion_spread
  double placement_mm = 2.0;        // each marker displaced by up to this much (uniform in a ball)
  void Check() const;
};

struct Actor {
  core::MarkerLayout layout;  // neutral_mm = this actor's neutral face in the head frame
  core::Fapu fapu;
  double scale = 1.0;
  Eigen::Vector3d proportions = Eigen::Vector3d::Ones();
};

// Requires every marker of `base` to have neutral_mm (throws Error naming the marker otherwise).
Actor MakeActor(const core::MarkerLayout& base, const ActorOptions& options, std::mt19937_64& rng);

}  // namespace facecap::sim
