#pragma once
// One simulated capture with everything the session writer needs (internal to sim/).
#include <cstdint>
#include <string>
#include <vector>

#include "core/emotion.h"
#include "core/speech/espeak_frontend.h"
#include "core/take.h"
#include "sim/actor_realistic.h"
#include "sim/articulation.h"
#include "sim/head_motion.h"
#include "sim/sync_signal.h"
#include "sim/tracker_artefacts.h"
#include "sim/tracker_model.h"

namespace facecap::sim {

struct SimulatedTake {
  std::string id;  // "<sentence>-<emotion>-<take number>"
  std::string sentence_id, text;
  core::Emotion emotion = core::Emotion::kNeutral;
  int take_number = 1;

  core::SpokenUtterance speech;
  ArticulatedTake truth;             // true articulation and head-frame markers
  std::vector<HeadPose> head_poses;  // lab_from_head per frame
  std::vector<HeadAngles> head_angles;
  Eigen::MatrixXd faps;              // frames × 38 true FAPs (FAPU)
  RealisticTruth realistic;          // the realistic actor only (present = false otherwise)
  core::Take markers;                // what the tracker recorded (labelled)
  TrackerLog tracker_log;
  std::vector<ArtefactRecord> artefacts;  // realistic actor only (truth/<take>/artefacts.csv)
  core::Take unlabelled;             // when asked for
  std::vector<TrackTruth> unlabelled_truth;

  // Timeline (filled by the session planner).
  double capture_start_s = 0.0;      // tracker clock, seconds since the session's clock zero
  std::string audio_file;            // relative to the session folder
  double audio_offset_s = 0.0;       // audio time of frame 0 in audio_file
  SmpteTimecode timecode;            // of frame 0 (LTC sync)
};

}  // namespace facecap::sim
