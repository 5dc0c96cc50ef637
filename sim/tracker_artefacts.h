#pragma once
// What a real labelled export (QTM with an AIM model: named trajectories) carries besides noise,
// occlusion gaps and dropped frames (sim/tracker_model.h), applied to the realistic actor's
// sessions only (docs/simulator.md, "Tracker artefacts"):
//   - label swaps: AIM exchanges the labels of two outer-lip markers for a few frames when they
//     come close while closing fast; decided from the TRUE positions, never at random times;
//   - spikes: a reflection near the lips (teeth, saliva) takes a lip marker's label for 1–5
//     frames, 3–10 mm from where the marker is;
//   - the far cheek lost: in a head turn beyond a yaw threshold the cameras on the far side no
//     longer see that side's cheek markers (5.1/5.3 or 5.2/5.4), until the head comes back;
//   - whole-face jumps: a calibration bump moves every marker, references too, by one small
//     rigid motion for one to a few frames.
// Everything done is returned as records (truth/<take>/artefacts.csv, docs/session-layout.md).
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/marker_layout.h"
#include "core/option_table.h"
#include "core/take.h"
#include "sim/tracker_model.h"

namespace facecap::sim {

struct TrackerArtefactOptions {
  bool enabled = true;                  // false: a realistic session without these artefacts
  // Swaps: a pair of outer-lip markers (8.1–8.8) closer than swap_distance_mm whose distance
  // shrinks faster than swap_closing_mm_s starts a closure; with swap_probability it swaps the
  // two labels from that frame for swap_min_frames … swap_max_frames frames.
  double swap_distance_mm = 16.0;
  double swap_closing_mm_s = 40.0;
  double swap_probability = 0.5;
  int swap_min_frames = 3, swap_max_frames = 12;
  // Spikes: Poisson, per second of take, on a random outer-lip marker.
  double spike_rate_hz = 0.4;
  double spike_min_mm = 3.0, spike_max_mm = 10.0;
  int spike_max_frames = 5;
  // Far cheek: lost from the first frame the face turns beyond cheek_loss_yaw_deg to one side
  // until it comes back within cheek_return_yaw_deg (hysteresis, as a camera's view comes back).
  double cheek_loss_yaw_deg = 9.0, cheek_return_yaw_deg = 7.0;
  // Jumps: Poisson per second of take; translation and rotation (about the markers' centroid).
  double jump_rate_hz = 0.05;
  double jump_min_mm = 1.0, jump_max_mm = 3.0;
  double jump_min_deg = 0.2, jump_max_deg = 0.5;
  int jump_max_frames = 3;
  // Throws OptionsError naming the field ("tracker_artefacts.spike_min_mm = 0 must be > 0").
  void Check() const;
};

// The one description of these options: `facecap simulate` flags and docs/simulator.md.
const core::OptionTable<TrackerArtefactOptions>& TrackerArtefactOptionTable();

struct ArtefactRecord {
  std::string kind;               // "swap", "spike", "far cheek", "jump"
  std::int64_t first_frame = 0;   // 0-based row
  std::int64_t frames = 0;
  std::vector<int> markers;       // layout indices (swap: the pair; jump: empty = every marker)
  double magnitude = 0.0;         // swap: true distance at onset (mm); spike: offset (mm); jump: translation (mm)
  double rotation_deg = 0.0;      // jump only
};

// The markers the artefacts act on, by feature point (any layout with MPEG-4 points works).
struct ArtefactMarkers {
  std::vector<int> lips;                       // outer lip 8.1–8.8
  std::vector<int> left_cheek, right_cheek;    // 5.1, 5.3 and 5.2, 5.4
  static ArtefactMarkers FromLayout(const core::MarkerLayout& layout);
};

// Applies the four artefacts to `take` (measured by ApplyTracker, lab frame) in place, in the
// order far cheek, swaps, spikes, jumps. `markers_head` are the true head-frame positions
// (frames × 3·markers) the swap rule reads; `yaw_rad` per frame. Far-cheek gaps are also added
// to `log` (cause "far cheek"). Deterministic for a given generator.
std::vector<ArtefactRecord> ApplyTrackerArtefacts(core::Take& take, const Eigen::MatrixXd& markers_head,
                                                  std::span<const double> yaw_rad, const ArtefactMarkers& markers,
                                                  const TrackerArtefactOptions& options, TrackerLog& log,
                                                  std::mt19937_64& rng);

// truth/<take>/artefacts.csv: kind,first_frame,frames,markers,magnitude_mm,rotation_deg (frames
// as in markers.c3d: `first_frame_number` + row; markers joined by '+').
std::string ArtefactsCsv(const std::vector<ArtefactRecord>& records, const core::MarkerLayout& layout,
                         std::int64_t first_frame_number);

}  // namespace facecap::sim
