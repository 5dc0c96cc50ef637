#pragma once
// FAP computation: the 38 marker-driven MPEG-4 FAPs of every frame from the head-frame markers,
// F = F0 + U⁻¹·M·(X − X0) (Beskow & Nordenberg eq. 1, core/mpeg4/fap_map.h).
//
// FAPU come from the session's measurement (context.fapu) when there is one, else are estimated
// from the layout's neutral face (core::EstimateFapu). X0, the neutral face the displacements are
// measured from, is either the take's own rest pose — the per-coordinate median of the head-frame
// markers over the first `neutral_window_s` (the actor rests in the pre-roll; a per-take neutral
// absorbs marker re-placement between takes and slow drift of the head-frame fit) — or the
// layout's neutral_mm.
#include <cstdint>

#include "core/mpeg4/fapu.h"
#include "prep/prep_take.h"

namespace facecap::prep {

struct FapOptions {
  // X0 from the layout's neutral positions (false, the default: the session's layout.json holds the
  // actor's measured neutral face, as the paper's X0) or from the take's first frames (true: for
  // layouts without a measured neutral; an actor who starts moving inside the window biases every
  // FAP of the take by a constant — on simulated takes up to ~6× the noise).
  bool neutral_from_first_frames = false;
  // Length of the rest window at the start of the take (s); at least one frame is always used.
  double neutral_window_s = 0.3;
  // Throws OptionsError naming the field: neutral_window_s finite and > 0.
  void Check() const;
};

struct FapSummary {
  std::int64_t frames = 0;
  std::int64_t complete_frames = 0;   // frames with all 38 FAPs finite
  std::int64_t missing_values = 0;    // NaN FAP values over all frames
  bool fapu_measured = false;         // context.fapu was used (else EstimateFapu of the layout)
  core::Fapu fapu;
  bool neutral_from_first_frames = false;
  std::int64_t neutral_frames = 0;    // frames in the rest window (0 when X0 is the layout's)
  int neutral_markers_from_layout = 0;  // markers without a valid sample in the window: layout neutral
};

// Reads take.head (RunHeadFrame first; samples that are NaN or flagged kInvalid count as missing;
// FapMap markers absent from the take are missing), context.fap_map (its M, F0 and marker order),
// context.fapu / context.layout. Writes take.faps (frames × 38 FAPU, columns in
// core::MarkerFapIds() order; a FAP is NaN in a frame exactly when a marker its row uses is
// missing there) and appends a "faps" history entry.
// Throws OptionsError for bad options; Error "take X, faps: the marker layout 'Y' is not a face
// layout (needs MPEG-4 facial markers and a FAP map); skipped" when !context.face_layout or there
// is no fap_map; Error naming the take when take.head is missing or has a different frame count
// from take.lab; and EstimateFapu's Error when no measured FAPU exist and the layout cannot give them.
FapSummary RunFaps(PrepTake& take, const SessionContext& context, const FapOptions& options);

}  // namespace facecap::prep
