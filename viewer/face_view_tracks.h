#pragma once
// What the studio's face view plays: one FAP stream per face in its grid, each placed on the open
// take's time line. Plain data without Qt widgets or VTK, so panels that make FAPs (the training
// panel's synthesis) can hand them over in a build without the renderer too, and workers can
// build them off the UI thread.
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/fap_sequence.h"
#include "prep/prep_take.h"

namespace facecap::viewer {

struct FaceTrack {
  std::string label;      // the face's caption: "recorded s001-happy-1", "synthesised happy", a file name
  core::FapSequence faps;  // plays at faps.fps whatever the take's rate (a frame holds until the next)
  double start_s = 0.0;   // take time of the stream's frame 0 (a recording shifted to start speaking with a synthesis)
};

// A frames × ids.size() matrix of FAP values (FAPU; NaN = not sent) as a stream at `fps`, FAP
// ids[k] in column k: prep's per-take FAPs and the corpus's (core::MarkerFapIds order), a
// synthesis's (its model's fap_ids).
core::FapSequence FapStream(const Eigen::MatrixXd& values, const std::vector<int>& ids, double fps, const std::string& name);

// The open session take's own FAPs, as prep computes them (prep::RunFaps: F = F0 + U⁻¹M(X − X0)
// over the take's head-frame markers, the session's FAP map and FAPU) — the "recorded" face.
// Throws what RunFaps throws (not a face layout, no head frame). `take` is the prep view of the
// studio's take: its lab and head markers.
FaceTrack RecordedTrack(prep::PrepTake take, const prep::SessionContext& context);

// A .fap file read for playing (io::ReadFap; at least one frame, 1..240 fps, else FormatError
// naming the file), labelled with its file name.
FaceTrack ReadFapTrack(const std::filesystem::path& file);

}  // namespace facecap::viewer
