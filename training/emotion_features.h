#pragma once
// Per-utterance features of FAP trajectories for the emotion classifier (emotion_classifier.h).
//
// An utterance's features are blocks of statistics, chosen by a FeatureSet. The per-FAP blocks
// (D = the number of FAP columns, 38 in a corpus) describe each FAP on its own; the coupling block
// describes how face regions move together. Why these blocks and which are on by default is
// measured in docs/model.md ("Recognisability"): on the realistic actor, whose emotion intensity
// varies from utterance to utterance and within one, the level statistics (mean, spread) carry
// the intensity as much as the emotion, while the tempo and coupling blocks do not scale with it.
#include <string>
#include <vector>

#include <Eigen/Core>

namespace facecap::train {

enum class FeatureBlock {
  kMean,       // D: mean over the finite frames (FAPU)
  kSpread,     // D: standard deviation (population) over the same frames (FAPU)
  kSpeed,      // D: mean |x[t+1] − x[t]|·fps over consecutive finite frames (FAPU/s); gaps never bridged
  kPeakSpeed,  // D: 90th percentile of those |velocities| (FAPU/s)
  kRange,      // D: 95th − 5th percentile of the values (FAPU)
  kTempo,      // 2D: mean |velocity| / SD (1/s; 0 for a constant FAP) and mean-crossings per second:
               //     how fast a FAP moves relative to how far, unchanged when the motion is scaled
  kCoupling,   // R(R−1)/2: Pearson correlation between the frame-wise means of R face regions
               //     (kRegions below; a region enters when any of its FAPs is a column): which parts
               //     of the face move together, unchanged when each is scaled
};

struct FeatureSet {
  std::vector<FeatureBlock> blocks;
  // The classifier's default (docs/model.md, "Recognisability", says why).
  static FeatureSet Default();
  // The set before issue 18: mean, spread, speed.
  static FeatureSet Legacy();
  // "mean+spread+tempo": names as in BlockName, joined by '+'. Throws Error naming an unknown
  // block, listing the known ones, or for an empty or repeated one.
  static FeatureSet Parse(const std::string& text);
  std::string Name() const;         // the same "mean+spread+…" form
  std::string Description() const;  // a phrase for reports
  bool Has(FeatureBlock block) const;
};

const char* BlockName(FeatureBlock block);

// A face region for the coupling block: its name and the MPEG-4 FAP ids averaged into it (signs
// as the FAP table defines them; a left/right pair of one action is averaged).
struct FaceRegion {
  const char* name;
  std::vector<int> fap_ids;
};
const std::vector<FaceRegion>& CouplingRegions();

// The features of one utterance: `faps` frames × D (FAPU; NaN = missing), columns the FAPs
// `fap_ids` (size D; needed by kCoupling only, may be empty otherwise), at `fps` frames per
// second. Blocks in the set's order. Each FAP column is treated on its own, so a NaN in one column
// does not drop the others' frames; coupling uses the frames where both regions are finite.
// Throws Error for fps <= 0, no columns, fap_ids of another size than D (when coupling is asked
// for), fewer than 2 regions present, or a column with no two consecutive finite frames.
Eigen::VectorXd EmotionFeatures(const Eigen::MatrixXd& faps, double fps, const std::vector<int>& fap_ids,
                                const FeatureSet& set);

// The legacy set (mean, spread, speed: 3·D values) of `faps`, as above.
Eigen::VectorXd EmotionFeatures(const Eigen::MatrixXd& faps, double fps);

}  // namespace facecap::train
