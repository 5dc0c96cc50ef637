#pragma once
// facecap-studio --edit OP (repeatable): edits made after the take opens, through the same panel
// calls a user's clicks make, so a studio process can be given unsaved edits from outside (the
// crash-journal test kills such a process and reopens the take; a session's edits can be
// reproduced from a script). OPs:
//   delete:MARKER:FIRST:LAST            the marker's samples in frames FIRST..LAST deleted
//   swap:MARKER:OTHER:FIRST:LAST        the two markers exchanged over the frames
//   trim:FIRST:LAST                     the take cut to frames FIRST..LAST
//   boundary:TIER:INDEX:DELTA_S         the boundary after file interval INDEX of TIER moved by
//                                       DELTA_S seconds of take time
//   label:TIER:INDEX:TEXT               interval INDEX of TIER relabelled TEXT
//   undo, redo
#include <QString>
#include <QStringList>

namespace facecap::viewer {

class MainWindow;

// Throws nothing: "" when the edit was made, else why not (a bad OP, an unknown marker, the panel's
// refusal).
QString ApplyScriptedEdit(MainWindow& window, const QString& op);
// Checks the OP's form without a take ("" or the problem), for the command line.
QString CheckScriptedEdit(const QString& op);

}  // namespace facecap::viewer
