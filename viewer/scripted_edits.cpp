#include "viewer/scripted_edits.h"

#include <QUndoStack>

#include "viewer/cleaning_panel.h"
#include "viewer/main_window.h"
#include "viewer/studio_context.h"
#include "viewer/timeline_panel.h"

namespace facecap::viewer {

namespace {

struct Parsed {
  QString verb;
  QStringList fields;
};

QString Parse(const QString& op, Parsed* parsed) {
  const QStringList parts = op.split(':');
  parsed->verb = parts.front();
  parsed->fields = parts.mid(1);
  const int n = static_cast<int>(parsed->fields.size());
  const auto expect = [&](int count, const char* form) -> QString {
    return n == count ? QString() : QString("--edit %1: expected %2").arg(op, form);
  };
  if (parsed->verb == "delete") return expect(3, "delete:MARKER:FIRST:LAST");
  if (parsed->verb == "swap") return expect(4, "swap:MARKER:OTHER:FIRST:LAST");
  if (parsed->verb == "boundary") return expect(3, "boundary:TIER:INDEX:DELTA_S");
  if (parsed->verb == "trim") return expect(2, "trim:FIRST:LAST");
  if (parsed->verb == "label") return n >= 3 ? QString() : QString("--edit %1: expected label:TIER:INDEX:TEXT").arg(op);
  if (parsed->verb == "undo" || parsed->verb == "redo") return expect(0, parsed->verb.toUtf8().constData());
  return QString("--edit %1: expected delete, swap, trim, boundary, label, undo or redo").arg(op);
}

}  // namespace

QString CheckScriptedEdit(const QString& op) {
  Parsed parsed;
  return Parse(op, &parsed);
}

QString ApplyScriptedEdit(MainWindow& window, const QString& op) {
  Parsed parsed;
  if (QString problem = Parse(op, &parsed); !problem.isEmpty()) return problem;
  StudioContext* context = window.context();
  const TakeData* take = context->take();
  if (!take) return "--edit " + op + ": no take is open";
  const QStringList& f = parsed.fields;
  const auto marker = [&](const QString& name) { return take->lab.FindMarker(name.toStdString()); };
  const int before = context->undo_stack()->index();
  if (parsed.verb == "delete" || parsed.verb == "swap") {
    const int m = marker(f[0]);
    const int other = parsed.verb == "swap" ? marker(f[1]) : 0;
    if (m < 0 || other < 0) return "--edit " + op + ": the take has no such marker";
    const int range = parsed.verb == "swap" ? 2 : 1;
    context->SelectMarker(m);
    window.cleaning()->SetRange(f[range].toLongLong(), f[range + 1].toLongLong() + 1);
    if (!(parsed.verb == "swap" ? window.cleaning()->Swap(other) : window.cleaning()->Delete()))
      return "--edit " + op + ": " + window.cleaning()->last_result();
  } else if (parsed.verb == "trim") {
    window.cleaning()->SetRange(f[0].toLongLong(), f[1].toLongLong() + 1);
    if (!window.cleaning()->Trim()) return "--edit " + op + ": " + window.cleaning()->last_result();
  } else if (parsed.verb == "boundary" || parsed.verb == "label") {
    const TakeLabels* labels = context->labels();
    if (!labels) return "--edit " + op + ": the take has no labels";
    const int index = f[1].toInt();
    if (parsed.verb == "boundary") {
      const core::LabelTier* tier = labels->annotation().FindTier(f[0].toStdString());
      if (!tier || index < 0 || index >= static_cast<int>(tier->intervals.size())) return "--edit " + op + ": no such interval";
      window.timeline()->MoveBoundary(f[0], index, labels->ToTake(tier->intervals[index].end_s) + f[2].toDouble());
    } else {
      window.timeline()->EditLabel(f[0], index, f.mid(2).join(':'));
    }
  } else if (parsed.verb == "undo") {
    context->Undo();
  } else {
    context->Redo();
  }
  return context->undo_stack()->index() == before ? "--edit " + op + ": nothing changed" : QString();
}

}  // namespace facecap::viewer
