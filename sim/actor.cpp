#include "sim/actor.h"

#include "core/error.h"
#include "core/options.h"

namespace facecap::sim {

void ActorOptions::Check() const {
  CheckOption(size_spread >= 0 && size_spread < 0.5, "actor", "size_spread", size_spread, "must be in [0, 0.5)");
  CheckOption(proportion_spread >= 0 && proportion_spread < 0.5, "actor", "proportion_spread", proportion_spread,
              "must be in [0, 0.5)");
  CheckOption(placement_mm >= 0 && placement_mm <= 10, "actor", "placement_mm", placement_mm, "must be in [0, 10]");
}

Actor MakeActor(const core::MarkerLayout& base, const ActorOptions& options, std::mt19937_64& rng) {
  options.Check();
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Actor actor;
  actor.layout = base;
  actor.scale = 1.0 + options.size_spread * unit(rng);
  for (int axis = 0; axis < 3; ++axis) actor.proportions[axis] = actor.scale * (1.0 + options.proportion_spread * unit(rng));
  for (auto& marker : actor.layout.markers) {
    if (!marker.neutral_mm) throw Error("marker layout \"" + base.name + "\": marker " + marker.name +
                                        " has no neutral_mm, which the simulator needs to place it");
    Eigen::Vector3d offset;
    do offset = Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    while (offset.squaredNorm() > 1.0);
    marker.neutral_mm = marker.neutral_mm->cwiseProduct(actor.proportions) + options.placement_mm * offset;
  }
  actor.layout.name = base.name + " (simulated actor)";
  actor.fapu = core::EstimateFapu(actor.layout);
  return actor;
}

}  // namespace facecap::sim
