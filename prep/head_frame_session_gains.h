#pragma once
// Session slide gains (docs/head-frame.md, "Session gains"): what each take's slide model learned
// about its references' skin, pooled over the takes prepared together.
//
// A take fits its references' slide gains (prep/head_frame_slide_model.h) from its own brow
// movement. In a take whose brows hold one posture the gain and a constant tilt trade against
// each other, so a take alone is fragile; the skin is the same in every take of a session. So
// prep runs the head frame twice on the takes whose references slid: first each fits its own
// gains, which HeadFrameModelBuilder pools weighted by what each take says about them (its
// information matrix); then each take is posed again with the pooled gains held.
//
// Each take's own fit goes into its take.json head-frame entry ("slide_model_take_fit": per
// reference the row-major gain and information). When only some takes are prepared (take_ids),
// the others' recorded fits join the pool, so a take prepared alone gets the gains of a
// whole-session run.
#include <string>

#include <nlohmann/json.hpp>

#include "core/take_info.h"
#include "prep/head_frame.h"
#include "prep/head_frame_slide.h"

namespace facecap::prep {

// The history key of a take's own slide-model fit.
inline constexpr const char* kSlideModelTakeFitKey = "slide_model_take_fit";

// {"ForeheadLeft": {"gain": [9, row-major], "information": [81, row-major]}, …} for the gains a
// take fitted itself; an empty object when it fitted none (no slide model, or gains given).
nlohmann::json SlideGainRecord(const HeadFrameSummary& summary);

// Adds a record as written by SlideGainRecord to the pool. Returns false, adding nothing, when
// the record is not one (wrong sizes, values not finite): `what` then says why.
bool AddSlideGainRecord(HeadFrameModelBuilder& builder, const nlohmann::json& record, std::string* what = nullptr);

// Whether a history entry is RunHeadFrame's own: the head stage also records the marker
// artefacts' step (an entry with "step": "marker artefacts").
bool IsHeadFrameFitEntry(const core::HistoryEntry& entry);

// The record in a take's last head-frame history entry; null when that entry has none (the take
// was not prepared, or by a facecap before session gains, or its references did not slide).
nlohmann::json LastSlideGainRecord(const core::TakeInfo& info);

}  // namespace facecap::prep
