// TimelineTracks' label tiers: painting interval and point tiers and the time selection, and the
// Praat-like keys, menus and in-place editor that turn into label-edit signals.
#include <algorithm>
#include <cmath>

#include <QContextMenuEvent>
#include <QInputDialog>
#include <QKeyEvent>
#include <QLineEdit>
#include <QMenu>
#include <QPainter>
#include <QTimer>

#include "viewer/studio_context.h"
#include "viewer/timeline_tracks.h"

namespace facecap::viewer {

namespace {

// The keys the tracks handle themselves while they have focus, ahead of the window's shortcuts
// (Ctrl+O and Ctrl+A may be menu shortcuts elsewhere in the window).
bool IsTrackKey(const QKeyEvent& key) {
  const Qt::KeyboardModifiers mods = key.modifiers() & (Qt::ControlModifier | Qt::AltModifier | Qt::ShiftModifier);
  switch (key.key()) {
    case Qt::Key_Left:
    case Qt::Key_Right:
    case Qt::Key_Up:
    case Qt::Key_Down:
    case Qt::Key_Backspace: return mods == Qt::AltModifier;
    case Qt::Key_Return:
    case Qt::Key_Enter:
    case Qt::Key_Delete: return mods == Qt::NoModifier;
    case Qt::Key_N:
    case Qt::Key_A:
    case Qt::Key_I:
    case Qt::Key_O: return mods == Qt::ControlModifier;
    default: return false;
  }
}

}  // namespace

void TimelineTracks::SelectTier(int tier) {
  if (tier < -1 || tier >= static_cast<int>(tiers_.size()) || tier == selected_tier_) return;
  selected_tier_ = tier;
  selected_boundary_ = selected_point_ = {};
  Invalidate();
}

int TimelineTracks::TierRow(const QString& name) const {
  for (int t = 0; t < static_cast<int>(tiers_.size()); ++t)
    if (QString::fromStdString(tiers_[t].name) == name) return t;
  return -1;
}

void TimelineTracks::SetCursor(double t_s) {
  cursor_s_ = std::clamp(t_s, 0.0, duration_s());
  update();
}

bool TimelineTracks::SelectNeighbourInterval(int step) {
  if (selected_tier_ < 0 || tiers_[selected_tier_].kind != core::TierKind::kInterval) return false;
  const auto& intervals = tiers_[selected_tier_].intervals;
  const StudioContext::TimeRange& selection = context_->time_selection();
  // From the selected interval (the selection's middle lies in it) or the one holding the cursor.
  const double from = !selection.empty() ? 0.5 * (selection.t0_s + selection.t1_s) : cursor_s_ >= 0 ? cursor_s_ : context_->time_s();
  int k = -1;
  for (int i = 0; i < static_cast<int>(intervals.size()); ++i)
    if (from >= intervals[i].start_s && from < intervals[i].end_s) k = i;
  const int next = k < 0 ? (step > 0 ? 0 : static_cast<int>(intervals.size()) - 1) : k + step;
  if (next < 0 || next >= static_cast<int>(intervals.size())) return false;
  const auto& interval = intervals[next];
  context_->SetTimeSelection(interval.start_s, interval.end_s);
  SetCursor(interval.start_s);
  // Keep it in view, as Praat scrolls to it.
  const double span = view_t1_ - view_t0_;
  if (interval.end_s - interval.start_s > span) SetView(interval.start_s, interval.end_s);
  else if (interval.start_s < view_t0_) SetView(interval.start_s, interval.start_s + span);
  else if (interval.end_s > view_t1_) SetView(interval.end_s - span, interval.end_s);
  return true;
}

void TimelineTracks::ZoomToSelection() {
  const StudioContext::TimeRange& selection = context_->time_selection();
  if (!selection.empty()) SetView(selection.t0_s, selection.t1_s);
}

void TimelineTracks::Zoom(double factor) {
  const double centre = 0.5 * (view_t0_ + view_t1_), half = 0.5 * (view_t1_ - view_t0_) * factor;
  SetView(centre - half, centre + half);
}

TimelineTracks::Hit TimelineTracks::PointNear(int tier, double x) const {
  Hit best;
  if (tier < 0 || tier >= static_cast<int>(tiers_.size()) || !tiers_[tier].editable) return best;
  double best_distance = kGrabPixels;
  const auto& points = tiers_[tier].points;
  for (int i = 0; i < static_cast<int>(points.size()); ++i)
    if (const double d = std::abs(TimeToX(points[i].t_s) - x); d <= best_distance) {
      best_distance = d;
      best = {tier, i};
    }
  return best;
}

void TimelineTracks::AddAtCursor() {
  if (selected_tier_ < 0 || !tiers_[selected_tier_].editable || !context_->take()) return;
  const double t = cursor_s_ >= 0 ? cursor_s_ : context_->time_s();
  const QString name = QString::fromStdString(tiers_[selected_tier_].name);
  if (tiers_[selected_tier_].kind == core::TierKind::kPoint) emit PointAdded(name, t, QString());
  else emit BoundaryAdded(name, t);
}

void TimelineTracks::RemoveSelected() {
  if (selected_boundary_.tier >= 0) {
    const auto& tier = tiers_[selected_boundary_.tier];
    emit BoundaryRemoved(QString::fromStdString(tier.name), tier.intervals[selected_boundary_.interval].index);
  } else if (selected_point_.tier >= 0) {
    const auto& tier = tiers_[selected_point_.tier];
    emit PointRemoved(QString::fromStdString(tier.name), tier.points[selected_point_.interval].index);
  }
}

bool TimelineTracks::event(QEvent* event) {
  if (event->type() == QEvent::ShortcutOverride && IsTrackKey(*static_cast<QKeyEvent*>(event))) {
    event->accept();
    return true;
  }
  if (event->type() == QEvent::KeyPress) {
    const auto* key = static_cast<QKeyEvent*>(event);
    if (key->key() == Qt::Key_Tab && !(key->modifiers() & (Qt::ControlModifier | Qt::AltModifier | Qt::ShiftModifier))) {
      emit PlaySelectionRequested();  // Praat's Tab, rather than moving the focus on
      return true;
    }
  }
  return QWidget::event(event);
}

void TimelineTracks::keyPressEvent(QKeyEvent* event) {
  if (!IsTrackKey(*event)) return QWidget::keyPressEvent(event);
  if (swallow_return_ && (event->key() == Qt::Key_Return || event->key() == Qt::Key_Enter)) {
    swallow_return_ = false;
    return event->accept();
  }
  switch (event->key()) {
    case Qt::Key_Left: SelectNeighbourInterval(-1); break;
    case Qt::Key_Right: SelectNeighbourInterval(1); break;
    case Qt::Key_Up: SelectTier(std::max(0, selected_tier_ - 1)); break;
    case Qt::Key_Down: SelectTier(std::min(static_cast<int>(tiers_.size()) - 1, selected_tier_ + 1)); break;
    case Qt::Key_Return:
    case Qt::Key_Enter: AddAtCursor(); break;
    case Qt::Key_Delete:
    case Qt::Key_Backspace: RemoveSelected(); break;
    case Qt::Key_N: ZoomToSelection(); break;
    case Qt::Key_A: ResetView(); break;
    case Qt::Key_I: Zoom(0.5); break;
    case Qt::Key_O: Zoom(2.0); break;
  }
  event->accept();
}

void TimelineTracks::contextMenuEvent(QContextMenuEvent* event) {
  const Row* row = RowAt(event->pos().y());
  if (!row || row->kind != Row::kTier) return;
  SelectTier(row->index);
  if (event->pos().x() < kLeft) return ShowTierMenu(row->index, event->globalPos());
  const bool points = tiers_[row->index].kind == core::TierKind::kPoint;
  QMenu menu(this);
  menu.setObjectName("tier_area_menu");
  QAction* add = menu.addAction(points ? "Add point at cursor" : "Add boundary at cursor\tEnter");
  add->setObjectName("add_at_cursor");
  add->setEnabled(tiers_[row->index].editable);
  QAction* remove = menu.addAction(points ? "Remove selected point" : "Remove selected boundary\tAlt+Backspace");
  remove->setObjectName("remove_selected");
  remove->setEnabled(points ? selected_point_.tier >= 0 : selected_boundary_.tier >= 0);
  QAction* chosen = menu.exec(event->globalPos());
  if (chosen == add) AddAtCursor();
  else if (chosen == remove) RemoveSelected();
}

void TimelineTracks::ShowTierMenu(int tier_index, const QPoint& global_pos) {
  const TakeLabels::Tier& tier = tiers_[tier_index];
  const QString name = QString::fromStdString(tier.name);
  QMenu menu(this);
  menu.setObjectName("tier_menu");
  auto item = [&](const QString& text, const char* object_name, bool enabled) {
    QAction* action = menu.addAction(text);
    action->setObjectName(object_name);
    action->setEnabled(enabled);
    return action;
  };
  QAction* rename = item("Rename tier…", "rename_tier", tier.editable);
  item("Insert interval tier…", "insert_interval_tier", context_->labels() != nullptr);
  QAction* add_point = item("Insert point tier…", "insert_point_tier", context_->labels() != nullptr);
  menu.addSeparator();
  QAction* remove = item("Remove tier", "remove_tier", tier.editable);
  QAction* chosen = menu.exec(global_pos);
  if (!chosen) return;
  if (chosen == remove) return emit TierRemoved(name);
  bool ok = false;
  if (chosen == rename) {
    const QString new_name = QInputDialog::getText(this, "Rename tier", QString("New name of tier \"%1\":").arg(name), QLineEdit::Normal, name, &ok);
    if (ok && !new_name.isEmpty() && new_name != name) emit TierRenamed(name, new_name);
    return;
  }
  const bool point = chosen == add_point;
  const QString new_name = QInputDialog::getText(this, point ? "Insert point tier" : "Insert interval tier", "Name of the new tier:",
                                                 QLineEdit::Normal, point ? "events" : "notes", &ok);
  if (!ok || new_name.isEmpty()) return;
  // After the tier whose title was clicked, in the file (a derived tier: at the end).
  const int position = tier.file_position >= 0 ? tier.file_position + 1
                                                : static_cast<int>(context_->labels()->annotation().tiers.size());
  emit TierInserted(position, new_name, point);
}

void TimelineTracks::EditText(const Row& row, const Hit& hit, bool point) {
  editing_ = hit;
  editing_point_ = point;
  if (!editor_) {
    editor_ = new QLineEdit(this);
    editor_->setObjectName("label_editor");
    connect(editor_, &QLineEdit::editingFinished, this, [this] {
      if (editing_.tier < 0 || !editor_->isVisible()) return;
      const Hit now = editing_;
      editing_ = {};
      editor_->hide();
      setFocus();
      swallow_return_ = true;
      QTimer::singleShot(0, this, [this] { swallow_return_ = false; });
      const auto& tier = tiers_[now.tier];
      const QString name = QString::fromStdString(tier.name);
      if (editing_point_) {
        const auto& edited = tier.points[now.interval];
        if (editor_->text().toStdString() != edited.label) emit PointLabelEdited(name, edited.index, editor_->text());
      } else {
        const auto& edited = tier.intervals[now.interval];
        if (editor_->text().toStdString() != edited.label) emit LabelEdited(name, edited.index, editor_->text());
      }
    });
  }
  const auto& tier = tiers_[hit.tier];
  double x0 = 0, x1 = 0;
  std::string label;
  if (point) {
    x0 = TimeToX(tier.points[hit.interval].t_s) - 30;
    x1 = x0 + 60;
    label = tier.points[hit.interval].label;
  } else {
    x0 = std::max<double>(kLeft, TimeToX(tier.intervals[hit.interval].start_s));
    x1 = std::min<double>(width(), TimeToX(tier.intervals[hit.interval].end_s));
    label = tier.intervals[hit.interval].label;
  }
  editor_->setGeometry(static_cast<int>(x0), row.top, std::max(60, static_cast<int>(x1 - x0)), row.height);
  editor_->setText(QString::fromStdString(label));
  editor_->show();
  editor_->setFocus();
  editor_->selectAll();
}

void TimelineTracks::PaintTier(QPainter& p, const Row& row) {
  const auto& tier = tiers_[row.index];
  if (tier.kind == core::TierKind::kPoint) return PaintPoints(p, row);
  const QColor fill = tier.editable ? QColor(52, 58, 72) : QColor(46, 50, 58);
  // Boxes and labels first, then every boundary over them (a neighbour's box would hide it).
  for (int pass = 0; pass < 2; ++pass)
    for (int i = 0; i < static_cast<int>(tier.intervals.size()); ++i) {
      const auto& interval = tier.intervals[i];
      double start = interval.start_s, end = interval.end_s;
      if (drag_.tier == row.index && drag_.interval == i) end = drag_t_;
      if (drag_.tier == row.index && drag_.interval == i - 1) start = drag_t_;
      const double x0 = TimeToX(start), x1 = TimeToX(end);
      if (x1 < kLeft || x0 > width()) continue;
      if (pass == 0) {
        const QRectF box(x0, row.top + 2, x1 - x0, row.height - 4);
        if (!interval.label.empty() && interval.label != "sil" && interval.label != "_") p.fillRect(box, fill);
        p.setPen(QColor(215, 220, 230));
        p.drawText(box, Qt::AlignCenter, QString::fromStdString(interval.label));
        continue;
      }
      const bool selected = selected_boundary_ == Hit{row.index, i};
      const bool dragged = drag_.tier == row.index && drag_.interval == i;
      const QColor colour = selected ? QColor(255, 90, 90) : tier.editable ? QColor(240, 170, 70) : QColor(120, 120, 130);
      p.setPen(QPen(colour, dragged || selected ? 2.5 : 1));
      p.drawLine(QPointF(x1, row.top), QPointF(x1, row.top + row.height));
    }
}

void TimelineTracks::PaintPoints(QPainter& p, const Row& row) {
  const auto& tier = tiers_[row.index];
  for (int i = 0; i < static_cast<int>(tier.points.size()); ++i) {
    const bool dragged = point_drag_ == Hit{row.index, i};
    const double x = TimeToX(dragged ? drag_t_ : tier.points[i].t_s);
    if (x < kLeft - 100 || x > width()) continue;
    const bool selected = selected_point_ == Hit{row.index, i};
    // A tick across the row with a small head, the label beside it (Praat draws points this way).
    p.setPen(QPen(selected ? QColor(255, 90, 90) : QColor(110, 200, 245), selected || dragged ? 2.5 : 1.5));
    p.drawLine(QPointF(x, row.top + 2), QPointF(x, row.top + row.height - 2));
    p.drawEllipse(QPointF(x, row.top + 4), 2.5, 2.5);
    p.setPen(QColor(215, 220, 230));
    p.drawText(QRectF(x + 4, row.top, 120, row.height), Qt::AlignVCenter | Qt::AlignLeft, QString::fromStdString(tier.points[i].label));
  }
}

void TimelineTracks::PaintSelection(QPainter& p) {
  const StudioContext::TimeRange& selection = context_->time_selection();
  if (selection.empty()) return;
  const double x0 = std::max<double>(kLeft, TimeToX(selection.t0_s)), x1 = std::min<double>(width(), TimeToX(selection.t1_s));
  if (x1 <= x0) return;
  p.fillRect(QRectF(x0, 0, x1 - x0, height()), QColor(120, 160, 255, 48));
  p.setPen(QColor(150, 180, 255, 160));
  p.drawLine(QPointF(x0, 0), QPointF(x0, height()));
  p.drawLine(QPointF(x1, 0), QPointF(x1, height()));
}

}  // namespace facecap::viewer
