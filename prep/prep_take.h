#pragma once
// The shared state of prep: one take as the stages see it, and the session context every stage
// reads. Each stage is a function `Summary RunX(PrepTake&, const SessionContext&, const XOptions&)`
// that reads what earlier stages produced, writes its own part, appends one entry to
// `history` (what it did, with numbers), and throws facecap::Error naming the take and the stage
// when it cannot do its job (e.g. "take s001-happy-1, head frame: only 2 reference markers").
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/annotation.h"
#include "core/marker_layout.h"
#include "core/mpeg4/fap_map.h"
#include "core/mpeg4/fapu.h"
#include "core/session.h"
#include "core/speech/viseme_map.h"
#include "core/take.h"
#include "core/take_info.h"

namespace facecap::prep {

// What every stage may read about the session (loaded once by the pipeline).
struct SessionContext {
  std::filesystem::path session_dir;
  core::SessionInfo info;
  core::MarkerLayout layout;                // with neutral positions (head frame, mm)
  bool face_layout = false;                 // the layout has ≥ 3 reference and MPEG-4 facial markers
  std::optional<core::Fapu> fapu;           // measured (session.json / layout.json) when known
  std::optional<core::FapMap> fap_map;      // data/fap_maps/<layout>.json when the layout is a face
  std::optional<core::VisemeMap> visemes;   // data/visemes/swedish25.json
};

struct PrepTake {
  std::string id;                           // take id (folder name under takes/)
  std::filesystem::path take_dir;
  core::TakeInfo info;                      // take.json as read; stages add to its history

  // Markers as recorded, lab frame, names in layout order when identified. Stages that change
  // samples (identify, gaps, filter) update positions and flags in place.
  core::Take lab;
  // Markers in the head frame (MPEG-4 axes, mm), same shape as `lab` (head frame stage).
  std::optional<core::Take> head;
  Eigen::MatrixXd head_pose;                // frames × 12: lab_from_head R row-major, then t (NaN when invalid)
  Eigen::MatrixXd head_angles;              // frames × 3: yaw, pitch, roll (rad)
  std::vector<double> head_residual_mm;     // per frame RMS of the reference fit (NaN when invalid)

  // Sync: audio time of frame 0 and the session's audio clock drift.
  std::optional<double> audio_offset_s;
  double drift_ppm = 0.0;
  std::string audio_file;                   // the session-relative file the offset refers to
                                            // (the sync stage writes the take's cut to takes/<id>/audio.wav)

  core::Annotation labels;                  // "words", "phones", "visemes" tiers in take time
  Eigen::MatrixXd faps;                     // frames × 38, FAPU, NaN where markers are missing

  // Appends a history entry of `stage` with `details` to info.
  void AddHistory(core::Stage stage, nlohmann::json details) { info.AddHistory(stage, std::move(details)); }
};

}  // namespace facecap::prep
