#pragma once
// The take's label tiers as the timeline shows and edits them, and where the take sits in its
// audio recording. Labels stay in the file they came from (the aligner's labels/<audio>.TextGrid
// that prep reads, in that file's own time), so a saved edit in the studio is what prep uses
// next; the timeline works in take time (s from frame 0) and maps through the take's sync. Edits
// change the annotation in memory (LabelEdit, viewer/label_history.h); saving the take writes
// the file (viewer/take_save.h).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/annotation.h"
#include "core/speech/viseme_map.h"
#include "prep/prep_take.h"
#include "viewer/label_history.h"
#include "viewer/take_document.h"

namespace facecap::viewer {

// Where take time t lies in a recording: file time = offset_s + t · scale.
struct TakeSync {
  std::string audio_file;   // session-relative
  double offset_s = 0.0;
  double scale = 1.0;       // 1 + drift_ppm · 1e-6
  std::string origin;       // "prep sync", "simulator truth"
};

// From take.json's last "sync fit" history entry (prep ran), else truth/<take>/sync.json
// (simulated sessions); nullopt when neither exists.
std::optional<TakeSync> FindTakeSync(const prep::SessionContext& context, const TakeData& take);

struct LabelSource {
  std::filesystem::path path;
  double offset_s = 0.0;  // file time of take time 0
  double scale = 1.0;     // file seconds per take second
  std::string origin;     // shown in the UI: "labels/session.TextGrid (prep sync)"
};

// Writes `annotation` to `path` atomically, format from the extension (io::WriteAnnotation). A
// TextGrid that exists keeps its form: its style (long, short, chronological), its encoding
// (UTF-8 with or without a BOM, UTF-16 LE/BE with or without a BOM; ISO 8859-1 while every label
// fits in it, else UTF-16 BE with a BOM as Praat writes) and its line ends (LF or CRLF). A new
// TextGrid is written as Praat writes one (long form; UTF-8 when ASCII, else UTF-16 BE).
void WriteLabelFile(const core::Annotation& annotation, const std::filesystem::path& path);

class TakeLabels {
 public:
  struct Interval {
    double start_s = 0.0, end_s = 0.0;  // take time
    std::string label;
    int index = -1;  // index in the file's tier; -1 for derived tiers
  };
  struct Point {
    double t_s = 0.0;  // take time
    std::string label;
    int index = -1;  // index in the file's tier
  };
  struct Tier {
    std::string name;
    bool editable = true;  // false for the derived visemes tier
    std::vector<Interval> intervals;  // interval tiers: those overlapping the take
    core::TierKind kind = core::TierKind::kInterval;
    std::vector<Point> points;  // point tiers: those inside the take
    int file_position = -1;     // index in the file's tiers; -1 for derived tiers
  };

  // Looks, in order, for takes/<id>/labels.TextGrid (take time), the aligner output prep would
  // read (prep::FindLabelFile: a per-recording file through the take's sync, or an aligner
  // export's per-take file in take time), and truth/<id>/phones.TextGrid (take time, simulated
  // sessions). nullopt with `note` saying what was looked for when none exists. Throws
  // facecap::Error when a file exists but cannot be read.
  static std::optional<TakeLabels> Load(const prep::SessionContext& context, const TakeData& take, std::string* note);
  TakeLabels(core::Annotation annotation, LabelSource source, double duration_s,
             std::optional<core::VisemeMap> visemes = std::nullopt);

  // The file's tiers ("words", "phones" first, then the others, interval and point tiers, in file
  // order), then "visemes" derived from the phones when the file has no visemes tier and a viseme
  // map is known.
  std::vector<Tier> Tiers() const;
  // Moves the boundary between intervals `index` and `index + 1` of `tier` to take time `t_s`,
  // clamped so that neither interval becomes shorter than 1 ms. Returns the take time used.
  // Throws Error for an unknown tier or index.
  double MoveBoundary(const std::string& tier, int index, double t_s);
  void SetLabel(const std::string& tier, int index, const std::string& label);
  // The same as edits, without changing anything: what MoveBoundary / SetLabel would do, with the
  // values before and after (file time). Throw Error for an unknown tier or index.
  LabelEdit PlanBoundaryMove(const std::string& tier, int index, double t_s) const;
  LabelEdit PlanLabel(const std::string& tier, int index, const std::string& label) const;
  // The other edits, planned the same way (take time in, file time in the edit). Each throws
  // Error naming the tier and what is wrong: an unknown tier or index, a boundary or point that
  // is already there, a duplicate or empty tier name.
  // A boundary in `tier` at t_s: the interval holding it is split, its label stays on the left.
  LabelEdit PlanAddBoundary(const std::string& tier, double t_s) const;
  // The boundary after interval `index` removed: the two intervals join, their labels joined as
  // Praat does (left + right, no separator).
  LabelEdit PlanRemoveBoundary(const std::string& tier, int index) const;
  // A new empty tier at file position `position` (0 = first), spanning the annotation's time
  // domain as Praat's new tiers do (an interval tier holds one empty interval over it).
  LabelEdit PlanInsertTier(int position, const std::string& name, core::TierKind kind) const;
  LabelEdit PlanRemoveTier(const std::string& tier) const;
  LabelEdit PlanRenameTier(const std::string& tier, const std::string& new_name) const;
  LabelEdit PlanAddPoint(const std::string& tier, double t_s, const std::string& label) const;
  LabelEdit PlanRemovePoint(const std::string& tier, int index) const;
  // Clamped between the neighbouring points (1 ms from each) and into the tier's domain.
  LabelEdit PlanMovePoint(const std::string& tier, int index, double t_s) const;
  LabelEdit PlanPointLabel(const std::string& tier, int index, const std::string& label) const;
  // ApplyLabelEdit on the annotation (throws Error when it does not fit).
  void Apply(const LabelEdit& edit, bool forward) { ApplyLabelEdit(annotation_, edit, forward); }
  // Writes the whole file back atomically (WriteLabelFile).
  void Save() const;

  const LabelSource& source() const { return source_; }
  const core::Annotation& annotation() const { return annotation_; }
  void set_annotation(core::Annotation annotation) { annotation_ = std::move(annotation); }
  // After a trim in memory (not saved yet): take time 0 is now `shift_s` later in the file and
  // the take lasts `duration_s`. The file itself is not touched.
  void ShiftTakeTime(double shift_s, double duration_s) {
    source_.offset_s += shift_s * source_.scale;
    duration_s_ = duration_s;
  }
  double ToTake(double file_s) const { return (file_s - source_.offset_s) / source_.scale; }
  double ToFile(double take_s) const { return source_.offset_s + take_s * source_.scale; }

 private:
  const core::LabelTier& FileTier(const std::string& name, core::TierKind kind = core::TierKind::kInterval) const;

  core::Annotation annotation_;
  LabelSource source_;
  double duration_s_ = 0.0;
  std::optional<core::VisemeMap> visemes_;
};

}  // namespace facecap::viewer
