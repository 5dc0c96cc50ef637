#include "viewer/take_save.h"

#include <memory>
#include <optional>

#include <QUndoStack>

#include "acquisition/catalog/catalog.h"
#include "core/io/registry.h"
#include "viewer/background_job.h"
#include "viewer/cleaning_ops.h"
#include "viewer/error_report.h"
#include "viewer/label_history.h"
#include "viewer/studio_context.h"
#include "viewer/take_edits.h"
#include "viewer/unsaved_edits.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

QString UpdateCatalogTiming(StudioContext* context, const core::TakeInfo& info, double shift_s, bool events_from_info) {
  // The catalog mirrors take.json's timing (frames, duration, start, dropped rows, events): keep
  // it in step, as the recorder does when it finalises a take.
  try {
    if (!context->session()) return {};
    acq::Catalog& catalog = context->session()->catalog();
    std::optional<acq::TakeRow> row = catalog.FindTake(info.take_id);
    if (!row) return {};
    acq::UpdateRowFromTake(info, *row);
    catalog.UpsertTake(*row);
    std::vector<acq::EventRow> events;
    if (events_from_info) {
      events = info.recording ? acq::EventRowsOfTake(info) : catalog.Events(info.take_id);
    } else {
      for (acq::EventRow event : catalog.Events(info.take_id)) {
        event.time_s -= shift_s;
        if (event.time_s >= 0 && event.time_s <= info.duration_s()) events.push_back(std::move(event));
      }
    }
    catalog.ReplaceEvents(info.take_id, events);
    context->NotifyCatalogChanged();  // the browser shows the new duration and frames
    return {};
  } catch (...) {
    return "; the catalog was not updated: " + DescribeCurrentException();
  }
}

namespace {

// What one save writes, gathered on the UI thread from the undo stack.
struct SaveRequest {
  std::shared_ptr<TakeData> take;
  std::filesystem::path session_dir;
  std::vector<std::string> marker_edits;  // in effect: the history lists them
  std::vector<TrimRange> trims;
  bool write_markers = false;
  std::optional<core::Annotation> labels;  // when the label file is written
  fs::path label_file;
  SavedLabelEdits label_edits;             // every label edit in effect
  int label_changes = 0;                   // of them, changed since the last save
  std::vector<fs::path> base_files;
};

}  // namespace

BackgroundJob* SaveOpenTake(StudioContext* context, QObject* parent) {
  const TakeData* open = context->take();
  if (!open) return nullptr;
  if (open->synthetic || !context->session()) {
    ReportError(nullptr, "Cannot save the take",
                "this take is not part of a session (a synthesised utterance or a file opened on its own): use File ▸ Export take markers");
    return nullptr;
  }
  if (const QString blocked = context->EditsBlocked(); !blocked.isEmpty()) {
    ReportError(nullptr, "Cannot save the take now", blocked);
    return nullptr;
  }
  auto request = std::make_shared<SaveRequest>();
  request->take = std::make_shared<TakeData>(*open);
  request->session_dir = context->session()->dir();
  const UnsavedEdits::Changes changes = context->unsaved()->Pending();
  const QUndoStack* stack = context->undo_stack();
  // The history lists the edits in effect (undone ones are not), the trims and the label edits.
  for (int i = 0; i < stack->index(); ++i) {
    const QUndoCommand* command = stack->command(i);
    if (dynamic_cast<const MarkerEditCommand*>(command)) request->marker_edits.push_back(stack->text(i).toStdString());
    if (const auto* trim = dynamic_cast<const TrimCommand*>(command)) request->trims.push_back(trim->range());
    if (const auto* label = dynamic_cast<const LabelEditCommand*>(command)) request->label_edits.edits.push_back(label->edit());
  }
  const int clean = stack->cleanIndex();
  for (int i = std::max(0, std::min(clean, stack->index())); i < std::max(clean, stack->index()); ++i)
    request->label_changes += dynamic_cast<const LabelEditCommand*>(stack->command(i)) != nullptr;
  // An unmodified take saved on request is written as before (markers and take.json).
  request->write_markers = changes.markers || !changes.labels;
  const TakeLabels* labels = context->labels();
  if (changes.labels && labels) {
    request->labels = labels->annotation();
    request->label_file = labels->source().path;
    request->label_edits.file = request->label_file.lexically_relative(request->session_dir).generic_string();
  }
  request->base_files = TakeBaseFiles(*request->take, labels);

  context->SetSaving(true);
  auto* job = BackgroundJob::Start(parent, "save take", [request, context](const JobControl&) -> std::function<void()> {
    TakeData& take = *request->take;
    if (request->labels) {
      const fs::path backup = KeepLabelBackup(request->label_file);
      WriteLabelFile(*request->labels, request->label_file);  // atomic, in the file's own form
      NoteStudioLabelWrite(request->label_file, backup);
      request->label_edits.backup = backup.lexically_relative(request->session_dir).generic_string();
      take.info.AddHistory(core::Stage::kStudioLabels, LabelHistoryDetails(request->label_edits, request->label_changes));
    }
    // take.json is written last (SaveTakeEdits does so too): until then it describes the old files.
    if (request->write_markers) SaveTakeEdits(take, request->marker_edits, request->trims);
    else take.info.Save(take.dir / "take.json");
    auto base = std::make_shared<std::vector<BaseFile>>(FingerprintFiles(request->session_dir, request->base_files));
    return [request, context, base] {
      context->SetSaving(false);
      const TakeData& saved = *request->take;
      const bool same = context->take() && context->take()->id == saved.id;
      if (same) {
        context->take()->info = saved.info;
        context->unsaved()->SetBase(*base);
        context->undo_stack()->setClean();  // removes the crash journal
      }
      QString catalog_note;
      if (!request->trims.empty()) {
        catalog_note = UpdateCatalogTiming(context, saved.info, ComposeTrims(request->trims).first / saved.rate_hz(), false);
        // The edits on the stack (and labels and audio in memory) are in the take's old frames;
        // the files on disk now are not: open the take again from them (this clears the stack).
        if (same) context->OpenTake(saved.id);
      }
      QStringList parts;
      if (request->write_markers) parts << QString("%1 marker edits").arg(request->marker_edits.size());
      if (!request->trims.empty()) parts << QString("trimmed to %1 frames").arg(saved.frames());
      if (request->labels)
        parts << QString("%1 label edits in %2").arg(request->label_edits.edits.size()).arg(QString::fromStdString(request->label_edits.file));
      context->NotifyTakeSaved(QString("saved %1 (%2)").arg(QString::fromStdString(saved.id), parts.join(", ")) + catalog_note);
    };
  });
  QObject::connect(job, &BackgroundJob::Finished, context, [context](bool ok, const QString& error) {
    if (ok) return;
    context->SetSaving(false);
    ReportError(nullptr, "Cannot save the take", error);
  });
  return job;
}

}  // namespace facecap::viewer
