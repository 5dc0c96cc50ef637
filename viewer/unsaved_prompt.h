#pragma once
// The studio's questions about unsaved work, each one function so every path asks the same way:
// Save / Discard / Cancel before the open take is left, Restore / Discard for a crash journal
// found when a take opens, and the confirmation of "Revert to recorded". They are real
// QMessageBoxes (object names "unsaved_prompt", "restore_offer", "revert_confirm"), also under
// tests, which answer them through QApplication::activeModalWidget.
#include <QString>

class QWidget;

namespace facecap::viewer {

class BackgroundJob;
class StudioContext;

// Off in --screenshot runs, where nobody could answer: the restore offer is not shown (the journal
// stays) and leaving a modified take counts as Cancel.
void SetInteractivePrompts(bool interactive);

enum class UnsavedChoice { kNoChanges, kSaved, kDiscarded, kCancelled };

// When the open take has unsaved changes: asks "Save the changes to take X before <action>?"
// (Save / Discard / Cancel). Save runs SaveOpenTake and waits for it (the event loop runs, user
// input is held back); a failed save counts as Cancel. Discard drops the changes and their
// journal (UnsavedEdits::Discard). A take outside a session offers Discard / Cancel only. The
// caller goes on unless kCancelled.
UnsavedChoice AskToSaveChanges(QWidget* parent, StudioContext* context, const QString& action);

// "Restore N unsaved edits from <time>?" for the open take's pending journal (Restore / Discard).
void OfferRestore(QWidget* parent, StudioContext* context);

// Revert to recorded (viewer/take_revert.h) for the open take: refused with the reason (reported),
// or confirmed (Revert / Cancel; unsaved changes are discarded with it) and run on a worker
// thread, after which the take is opened again from its files. Returns the job, or nullptr when
// refused or cancelled.
BackgroundJob* RevertOpenTake(QWidget* parent, StudioContext* context);

}  // namespace facecap::viewer
