#pragma once
// How the studio tells a user that something failed. Every failure reaches the user as one clear
// message naming the file and what was wrong (the libraries' FormatError/IoError texts already do);
// in an interactive session it is a dialog, in headless runs (--screenshot, tests) it goes to
// stderr and a list tests can read, because a modal dialog there would hang the run.
#include <exception>

#include <QString>
#include <QStringList>

class QWidget;

namespace facecap::viewer {

// The message of an exception as a user should read it (JSON parser errors get the file context
// the caller passes in `context`, e.g. "takes/s001-happy-1/take.json").
QString DescribeException(const std::exception& error, const QString& context = {});
// For catch (...) blocks: describes std::current_exception().
QString DescribeCurrentException(const QString& context = {});

void SetHeadlessErrors(bool headless);
bool HeadlessErrors();
// Shows `message` (dialog, or stderr when headless) and remembers it for RecentErrors().
void ReportError(QWidget* parent, const QString& title, const QString& message);
// Errors reported since the last call (and clears them); for tests and --screenshot's exit code.
QStringList TakeRecentErrors();

}  // namespace facecap::viewer
