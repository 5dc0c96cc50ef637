#include "viewer/unsaved_prompt.h"

#include <memory>

#include <QEventLoop>
#include <QMessageBox>
#include <QPushButton>
#include <QUndoStack>

#include "core/error.h"
#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/studio_context.h"
#include "viewer/take_revert.h"
#include "viewer/take_save.h"
#include "viewer/unsaved_edits.h"

namespace facecap::viewer {

namespace {

bool interactive_prompts = true;

QString Plural(std::int64_t n, const QString& one) { return QString("%1 %2%3").arg(n).arg(one, n == 1 ? "" : "s"); }

// Runs the event loop until `job` finishes; user input waits meanwhile (a click on another take
// must not race the save). Returns its success.
bool WaitForSave(BackgroundJob* job) {
  bool ok = false;
  QEventLoop loop;
  QObject::connect(job, &BackgroundJob::Finished, &loop, [&](bool success, const QString&) {
    ok = success;
    loop.quit();
  });
  loop.exec(QEventLoop::ExcludeUserInputEvents);
  return ok;
}

}  // namespace

void SetInteractivePrompts(bool interactive) { interactive_prompts = interactive; }

UnsavedChoice AskToSaveChanges(QWidget* parent, StudioContext* context, const QString& action) {
  UnsavedEdits* unsaved = context->unsaved();
  const TakeData* take = context->take();
  if (!take || !unsaved->modified()) return UnsavedChoice::kNoChanges;
  if (!interactive_prompts) return UnsavedChoice::kCancelled;
  const UnsavedEdits::Changes changes = unsaved->Pending();
  const QString id = QString::fromStdString(take->id);
  const bool in_session = !take->synthetic && context->session();
  QMessageBox box(QMessageBox::Warning, "Unsaved changes",
                  QString("Take %1 has %2.").arg(id, Plural(changes.count, "unsaved change")),
                  in_session ? QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel : QMessageBox::Discard | QMessageBox::Cancel,
                  parent);
  box.setObjectName("unsaved_prompt");
  box.setInformativeText(in_session ? QString("Save them before %1?").arg(action)
                                    : QString("It is not part of a session, so it cannot be saved there (File ▸ Export take "
                                              "markers… writes it anywhere). Discard the changes before %1?")
                                          .arg(action));
  box.setDetailedText(changes.texts.join("\n"));
  box.setDefaultButton(in_session ? QMessageBox::Save : QMessageBox::Cancel);
  box.setEscapeButton(QMessageBox::Cancel);
  const int answer = box.exec();
  if (answer == QMessageBox::Save) {
    BackgroundJob* job = SaveOpenTake(context, parent);
    return job && WaitForSave(job) ? UnsavedChoice::kSaved : UnsavedChoice::kCancelled;
  }
  if (answer == QMessageBox::Discard) {
    unsaved->Discard();
    return UnsavedChoice::kDiscarded;
  }
  return UnsavedChoice::kCancelled;
}

void OfferRestore(QWidget* parent, StudioContext* context) {
  UnsavedEdits* unsaved = context->unsaved();
  if (!unsaved->has_pending() || !context->take()) return;
  if (!interactive_prompts) {
    context->ShowStatus("take " + QString::fromStdString(context->take()->id) + " has unsaved edits from a crash: open it in the studio to restore them");
    return;
  }
  const QString id = QString::fromStdString(context->take()->id);
  QMessageBox box(QMessageBox::Question, "Restore unsaved edits",
                  QString("Restore %1 from %2?").arg(Plural(unsaved->pending_count(), "unsaved edit"), unsaved->pending_time()),
                  QMessageBox::NoButton, parent);
  box.setObjectName("restore_offer");
  QString text = QString("facecap-studio stopped before these edits of take %1 were saved. Restore puts them back as unsaved "
                         "changes you can undo or save; Discard deletes them.")
                     .arg(id);
  if (!unsaved->pending_note().isEmpty()) text += "\n\n" + unsaved->pending_note();
  box.setInformativeText(text);
  QPushButton* restore = box.addButton("Restore", QMessageBox::AcceptRole);
  restore->setObjectName("restore");
  box.addButton(QMessageBox::Discard);
  box.setDefaultButton(restore);
  box.exec();
  if (box.clickedButton() == restore) unsaved->RestorePending();
  else if (box.clickedButton() == box.button(QMessageBox::Discard)) unsaved->DiscardPending();
  // Closed without an answer: the journal stays; it is kept aside when new edits begin.
}

BackgroundJob* RevertOpenTake(QWidget* parent, StudioContext* context) {
  const TakeData* take = context->take();
  if (!take) return nullptr;
  auto plan = std::make_shared<RevertPlan>();
  try {
    if (take->synthetic || !context->session()) throw Error("this take is not part of a session: there is no recording to revert to");
    if (const QString blocked = context->EditsBlocked(); !blocked.isEmpty()) throw Error(blocked.toStdString());
    *plan = PlanRevert(take->info, context->session()->dir(), take->dir);
  } catch (...) {
    ReportError(parent, "Cannot revert the take", DescribeCurrentException());
    return nullptr;
  }
  const QString id = QString::fromStdString(take->id);
  QStringList lines;
  for (const std::string& line : plan->Describe()) lines << "• " + QString::fromStdString(line);
  QString text = lines.join("\n") + QString("\n\nThe files it replaces are kept in takes/%1/studio_reverted/.").arg(id);
  if (const std::int64_t n = context->unsaved()->unsaved_count(); n > 0) text += "\n" + Plural(n, "unsaved change") + " will be discarded too.";
  QMessageBox box(QMessageBox::Question, "Revert to recorded", QString("Revert take %1 to what was recorded?").arg(id),
                  QMessageBox::Cancel, parent);
  box.setObjectName("revert_confirm");
  box.setInformativeText(text);
  QPushButton* revert = box.addButton("Revert", QMessageBox::DestructiveRole);
  revert->setObjectName("revert");
  box.setDefaultButton(QMessageBox::Cancel);
  box.exec();
  if (box.clickedButton() != revert) return nullptr;

  context->unsaved()->Discard();
  context->SetSaving(true);  // no edits while the files change under the take
  auto* job = BackgroundJob::Start(parent, "revert take", [plan, context](const JobControl&) -> std::function<void()> {
    auto result = std::make_shared<RevertResult>(RevertTake(*plan));
    return [plan, result, context] {
      context->SetSaving(false);
      const QString note = UpdateCatalogTiming(context, result->info, 0.0, true);
      context->ShowStatus(QString("take %1 reverted to recorded; the replaced files are in %2%3")
                              .arg(QString::fromStdString(plan->take_id),
                                   QString::fromStdString(result->kept_aside.lexically_relative(plan->session_dir).generic_string()),
                                   note));
      context->OpenTake(plan->take_id);
    };
  });
  QObject::connect(job, &BackgroundJob::Finished, context, [context, parent](bool ok, const QString& error) {
    if (ok) return;
    context->SetSaving(false);
    ReportError(parent, "Cannot revert the take", error);
  });
  return job;
}

}  // namespace facecap::viewer
