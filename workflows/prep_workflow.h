#pragma once
// The prep workflow the CLI (`facecap prep`) and the studio's prep panel both run: prep over the
// session (prep/pipeline.h), then the session catalog brought in step with what the takes'
// histories now hold. Prep itself must not depend on the catalog (acquisition owns it), so the
// two meet here, once.
#include <filesystem>
#include <string>

#include "core/progress.h"
#include "prep/pipeline.h"

namespace facecap::workflows {

struct PrepWorkflowReport {
  prep::PrepReport prep;
  int catalog_updated = 0;     // takes whose catalog status moved on
  std::string catalog_warning; // why the catalog could not be updated (it can be rebuilt), else empty
};

// Runs prep::RunPrep, then sets each prepared take's catalog status to what its take.json history
// supports (core::ProgressStatus: "labelled", "cleaned"); a take the user rejected stays rejected.
// Throws what RunPrep throws; a catalog failure is a warning in the report, not an error.
PrepWorkflowReport RunPrepWorkflow(const std::filesystem::path& session_dir, const prep::PrepOptions& options,
                                   const JobControl& job = {});

}  // namespace facecap::workflows
