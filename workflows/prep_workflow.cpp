#include "workflows/prep_workflow.h"

#include "acquisition/catalog/catalog.h"
#include "core/error.h"
#include "core/take_info.h"

namespace facecap::workflows {

PrepWorkflowReport RunPrepWorkflow(const std::filesystem::path& session_dir, const prep::PrepOptions& options,
                                   const JobControl& job) {
  PrepWorkflowReport report;
  report.prep = prep::RunPrep(session_dir, options, job);
  try {
    acq::Catalog catalog = acq::Catalog::Open(session_dir);
    catalog.Rebuild();  // takes written without a catalog (a simulated session) get their rows
    for (const auto& take : report.prep.takes) {
      if (!take.ok) continue;
      const std::optional<acq::TakeRow> row = catalog.FindTake(take.id);
      if (!row || row->status == "rejected") continue;
      const std::string status = core::ProgressStatus(core::TakeInfo::Load(core::TakeInfoPath(session_dir, take.id)));
      if (status == row->status) continue;
      catalog.SetStatus(take.id, status);
      ++report.catalog_updated;
    }
  } catch (const Error& error) {
    report.catalog_warning = std::string("the catalog was not updated (rebuild it with `facecap takes`): ") + error.what();
  }
  return report;
}

}  // namespace facecap::workflows
