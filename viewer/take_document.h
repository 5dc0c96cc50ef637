#pragma once
// One take as the studio holds it: the markers (lab frame, as in markers.c3d), the head-frame copy
// prep's head-frame stage computes, take.json, and the per-sample flags the studio saved earlier.
// Plain data without Qt, loaded off the UI thread (LoadTakeData) and then owned by the UI thread.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include "core/marker_layout.h"
#include "core/progress.h"
#include "core/take.h"
#include "core/take_info.h"
#include "prep/prep_take.h"

namespace facecap::viewer {

// A run of frames [first, first + frames) of one marker.
struct SampleRun {
  int marker = 0;
  std::int64_t first = 0;
  std::int64_t frames = 0;
  std::int64_t end() const { return first + frames; }
  bool operator==(const SampleRun&) const = default;
};

struct TakeData {
  std::string id;
  std::filesystem::path dir;
  core::TakeInfo info;                 // take.json as on disk (a file opened on its own: a stand-in)
  core::Take lab;                      // markers.c3d, flags from take.json "studio" applied
  std::vector<core::MarkerRole> roles; // per marker; kOther when the layout does not know it
  std::vector<int> layout_index;       // per marker: index in the session layout, or -1
  std::optional<core::Take> head;      // head frame (MPEG-4 axes), when the layout is a face
  Eigen::MatrixXd head_pose;           // frames × 12 lab_from_head (R row-major, t), NaN when invalid
  std::string head_note;               // why there is no head frame (shown in the UI)
  // Not a take of the open session (a synthesised utterance, or a marker file opened on its own):
  // shown and exported, never saved into a session.
  bool synthetic = false;
  std::optional<core::MarkerLayout> own_layout;  // the layout a file opened on its own matched
  // markers_unlabelled.c3d (tracks U<id>, same rows as `lab`) when the take was recorded from an
  // unlabelled stream; unlabelled_note says why there is none. The cleaning panel assigns its
  // tracks to labels; a trim cuts it with the take.
  std::optional<core::Take> unlabelled;
  std::string unlabelled_note;

  std::int64_t frames() const { return lab.frame_count(); }
  double rate_hz() const { return lab.rate_hz; }
  bool HasHead() const { return head.has_value(); }
  // True when frame `f` has a valid lab_from_head pose.
  bool PoseValid(std::int64_t f) const;
  // Recomputes head-frame samples of `marker` in [first, end) from the lab samples (after an edit).
  void UpdateHead(int marker, std::int64_t first, std::int64_t end);
};

struct LoadTakeOptions {
  bool head_frame = true;  // run prep's head-frame stage (needs a face layout)
};

// Reads <session>/takes/<take_id>: take.json (core::TakeInfo), markers.c3d, saved studio flags,
// and (options) the head frame. Throws facecap::Error naming the file and the problem.
// Safe to call from a worker thread (reads only; the context is not modified).
TakeData LoadTakeData(const prep::SessionContext& context, const std::string& take_id,
                      const LoadTakeOptions& options = {}, const JobControl& job = {});

// Reads a marker file (.c3d, .trc, .tsv) on its own, outside a session: id = the file name. When
// its markers are those of `layout` (data/layouts/paper29.json by default: ≥ 3 reference and
// some facial markers by name) it gets the layout's roles and prep's head frame; otherwise lab
// frame only, with head_note saying why. Throws what io::ReadTake throws.
TakeData LoadTakeFile(const std::filesystem::path& file, const JobControl& job = {});

// Maximal runs of frames where `marker` is missing (no position), in frame order.
std::vector<SampleRun> MissingRuns(const core::Take& take, int marker);
// Runs where `(flags & mask) != 0`.
std::vector<SampleRun> FlagRuns(const core::Take& take, int marker, std::uint8_t mask);

}  // namespace facecap::viewer
