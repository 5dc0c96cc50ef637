// Loading a session and its takes for prep, and the stage list.
#include <algorithm>
#include <sstream>

#include "core/data_dir.h"
#include "core/error.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"
#include "core/options.h"
#include "prep/pipeline.h"

namespace facecap::prep {
std::set<Stage> ParseStages(const std::string& list) {
  std::set<Stage> stages;
  if (list == "all") return {std::begin(kPrepStages), std::end(kPrepStages)};
  std::stringstream stream(list);
  for (std::string item; std::getline(stream, item, ',');) {
    const std::optional<Stage> stage = core::ParseStage(item);
    if (!stage || std::find(std::begin(kPrepStages), std::end(kPrepStages), *stage) == std::end(kPrepStages) ||
        item != core::ToString(*stage))
      throw OptionsError("unknown prep stage \"" + item + "\"; stages are identify, head, gaps, filter, sync, labels, faps, export (or all)");
    stages.insert(*stage);
  }
  return stages;
}

void PrepOptions::Check() const {
  CheckOption(!stages.empty(), "prep", "stages", "[]", "must name at least one stage");
  CheckOption(threads >= 0, "prep", "threads", threads, "must be >= 0");
  std::set<std::string> seen;
  for (const auto& id : take_ids) {
    CheckOption(!id.empty(), "prep", "take_ids", "\"\"", "must not contain an empty take id");
    CheckOption(seen.insert(id).second, "prep", "take_ids", id, "is named twice");
  }
  identify.Check();
  marker_artefacts.Check();
  head_frame.Check();
  gap_fill.Check();
  filter.Check();
  sync.Check();
  labels.Check();
  faps.Check();
  export_split.Check();
}

SessionContext LoadSessionContext(const std::filesystem::path& session_dir) {
  SessionContext context;
  context.session_dir = session_dir;
  context.info = core::SessionInfo::Load(session_dir / "session.json");
  std::filesystem::path layout_file = context.info.marker_layout.empty() ? session_dir / "layout.json"
                                                                         : session_dir / context.info.marker_layout;
  if (!std::filesystem::exists(layout_file) && !context.info.marker_layout.empty())
    layout_file = core::DataFile("layouts/" + context.info.marker_layout + ".json");
  context.layout = core::MarkerLayout::Load(layout_file);
  context.fapu = context.info.fapu;
  if (!context.fapu) context.fapu = core::FapuFromLayoutFile(layout_file);
  const int references = static_cast<int>(context.layout.IndicesWithRole(core::MarkerRole::kReference).size());
  const int facial = static_cast<int>(context.layout.IndicesWithRole(core::MarkerRole::kFacial).size());
  context.face_layout = references >= 3 && facial > 0 && context.layout.FindFeaturePoint("8.3") >= 0;
  if (context.face_layout) {
    if (!context.fapu) context.fapu = core::EstimateFapu(context.layout);
    // The FAP map of the layout: data/fap_maps/<layout name>.json, falling back to paper29's.
    std::string name = context.layout.name.substr(0, context.layout.name.find(' '));
    std::filesystem::path map_file;
    try {
      map_file = core::DataFile("fap_maps/" + name + ".json");
    } catch (const IoError&) {
      map_file = core::DataFile("fap_maps/paper29.json");
    }
    context.fap_map = core::FapMap::Load(map_file, context.layout, *context.fapu);
  }
  context.visemes = core::VisemeMap::Default();
  return context;
}

PrepTake LoadPrepTake(const SessionContext& context, const std::string& take_id, bool unlabelled) {
  PrepTake take;
  take.id = take_id;
  take.take_dir = context.session_dir / "takes" / take_id;
  take.info = core::TakeInfo::Load(take.take_dir / "take.json");
  if (unlabelled) {
    take.lab = io::ReadTake(take.take_dir / take.info.markers_unlabelled.value_or("markers_unlabelled.c3d"));
  } else {
    take.lab = io::ReadTake(take.take_dir / take.info.markers);
    // The studio's flags belong to markers.c3d's rows (the unlabelled tracks have none).
    if (take.info.studio) core::ApplyFlagRuns(take.info.studio->flags, take.lab);
  }
  if (take.info.audio_file) take.audio_file = *take.info.audio_file;
  return take;
}

}  // namespace facecap::prep
