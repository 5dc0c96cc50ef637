#pragma once
// The realistic actor's face for one take: from the oral articulation the generator produced (its
// 11 articulators, no held posture) to 30 actions per frame and the head-frame markers, with the
// utterance's emotion on its envelope, breathing, swallowing, blinks, small independent movements
// and sliding reference skin (docs/simulator.md).
#include <random>

#include "sim/actor.h"
#include "sim/actor_realistic.h"
#include "sim/articulation.h"

namespace facecap::sim {

// Replaces take.markers_head and take.mouth_opening_mm; fills `truth` (emotion must already hold
// the utterance's draw; its envelope is placed here). Deterministic for a given generator state.
void ApplyRealisticFace(const RealisticActor& realistic, const Actor& actor, const ActionBasis& basis,
                        ArticulatedTake& take, RealisticTruth& truth, std::mt19937_64& rng);

}  // namespace facecap::sim
