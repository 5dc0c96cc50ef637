#pragma once
// Rules every label format shares (TextGrid, HTK, JSON, BAS): what makes a tier valid, the one
// repair readers make, and the normal form the TextGrid writer needs.
//
// Decision on disorder: intervals that end before they start, start before the previous one
// ends, or points out of time order are errors (FormatError from readers, Error from writers),
// because prep relies on ordered, non-overlapping tiers and silently re-sorting would hide a
// broken aligner. The one repair: an overlap of at most kOverlapToleranceS (rounding by a writer
// that printed fewer digits for one end than for the next start) is closed by moving the later
// start to the earlier end. Zero-length intervals and points at equal times are kept.
#include <string>

#include "core/annotation.h"

namespace facecap::io::labels {

inline constexpr double kOverlapToleranceS = 1e-9;

// Appends to the tier, enforcing the rules above. Returns "" or what is wrong ("starts at 0.2,
// before the previous interval ends at 0.3") for the caller to place in its FormatError.
std::string AppendInterval(core::LabelTier& tier, core::Interval interval);
std::string AppendPoint(core::LabelTier& tier, core::PointLabel point);

// Widens each tier's domain to cover its entries and the annotation's to cover its tiers
// (readers call it so that an Annotation's domains always hold their content).
void FitDomains(core::Annotation& annotation);

// Throws Error naming tier and entry when the annotation breaks the rules above or has a
// non-finite time.
void CheckWritable(const core::Annotation& annotation);

// A copy with fitted domains and every interval tier covering its domain: gaps (and an empty
// tier) become empty intervals, as Praat requires. Calls CheckWritable.
core::Annotation CoverTiers(const core::Annotation& annotation);

// "tier 2 (\"phones\")" for messages.
std::string DescribeTier(std::size_t index, const std::string& name);

}  // namespace facecap::io::labels
