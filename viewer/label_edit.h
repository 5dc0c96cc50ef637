#pragma once
// One label edit as plain data (no Qt): what the undo stack, the crash journal and take.json's
// "studio labels" history entries hold, and how it is applied to or taken back from a label
// file's annotation.
//
// An edit names the file's own tier (by name) and interval or point index, with its values in the
// file's own time (audio time for the aligner's labels/<audio>.TextGrid), so it stays valid
// whatever the take's sync or trims do to take time. It carries the values before and after (a
// removed tier carries the whole tier), so it can be undone from the file alone after the take is
// reopened, and every application first checks that the file still holds the values it starts
// from ("the file changed since").
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "core/annotation.h"

namespace facecap::viewer {

struct LabelEdit {
  enum class Kind {
    kBoundary,        // move the boundary between intervals `index` and `index + 1`: old_s → new_s
    kLabel,           // the label of interval `index`: old_label → new_label
    kAddBoundary,     // split interval `index` at new_s: the left keeps old_label, the right gets
                      // new_label ("" from the studio, as Praat does)
    kRemoveBoundary,  // join intervals `index` and `index + 1` (boundary at old_s): left old_label,
                      // right right_label, joined new_label (old_label + right_label, as Praat)
    kInsertTier,      // insert `tier_content` (named `tier`) at file position `index`
    kRemoveTier,      // remove tier `tier`, at file position `index`, holding `tier_content`
    kRenameTier,      // tier `tier` becomes `new_name`
    kAddPoint,        // point `index` of point tier `tier` at new_s labelled new_label
    kRemovePoint,     // point `index` at old_s labelled old_label
    kMovePoint,       // point `index`: old_s → new_s (it stays between its neighbours)
    kPointLabel,      // point `index`: old_label → new_label
  };
  Kind kind = Kind::kBoundary;
  std::string tier;
  int index = 0;  // interval, point or tier position as above
  double old_s = 0.0, new_s = 0.0;
  std::string old_label, new_label;
  std::string right_label;                    // kRemoveBoundary
  std::string new_name;                       // kRenameTier
  std::optional<core::LabelTier> tier_content;  // kInsertTier, kRemoveTier
  bool operator==(const LabelEdit& other) const;
};

// Equal names, kinds, domains and entries (times compared exactly).
bool SameTier(const core::LabelTier& a, const core::LabelTier& b);

// Applies the edit (`forward`) or takes it back on `annotation`. Throws facecap::Error naming the
// tier and interval (or point) when the tier or entry does not exist, or when the current value is
// not the one the edit starts from (old for forward, new when taking it back): the file changed
// since.
void ApplyLabelEdit(core::Annotation& annotation, const LabelEdit& edit, bool forward);
// The same check without changing anything; the reason in `why` when false.
bool LabelEditFits(const core::Annotation& annotation, const LabelEdit& edit, bool forward, std::string* why = nullptr);

// {"op", "tier", ...} with "op" one of "boundary", "label" (both with "interval", "old", "new" as
// before), "add boundary", "remove boundary", "insert tier", "remove tier", "rename tier",
// "add point", "remove point", "move point", "point label" (times in seconds, a tier as
// {"name", "kind", "start", "end", "intervals": [[start, end, label]…] | "points": [[t, label]…]}).
nlohmann::json LabelEditToJson(const LabelEdit& edit);
// Throws facecap::Error when `json` is not such an object.
LabelEdit LabelEditFromJson(const nlohmann::json& json);

}  // namespace facecap::viewer
