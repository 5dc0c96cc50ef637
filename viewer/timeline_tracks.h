#pragma once
// The timeline's tracks, painted: a time ruler, the audio channels' waveforms, the label tiers
// (interval and point tiers; boundaries and points draggable, labels editable by double-click),
// the selected marker's x/y/z curves with its gaps and filled/edited stretches, and an overview
// of missing markers. Wheel zooms around the mouse, shift+wheel pans.
//
// Label editing as in Praat's TextGrid editor (the gestures are in docs/studio.md): a click in a
// tier selects the tier, puts the cursor there and selects the interval under it; a drag in the
// ruler or audio rows selects a stretch of time (the context's time selection, shaded in every
// row); a click on a boundary or point selects it. Keys while the tracks have focus: Enter adds a
// boundary (a point in a point tier) at the cursor in the selected tier, Delete or Alt+Backspace
// removes the selected boundary or point, Alt+Left/Right select the previous/next interval,
// Alt+Up/Down the previous/next tier, Ctrl+N zooms to the selection, Ctrl+A shows all, Ctrl+I /
// Ctrl+O zoom in/out, Tab plays the selection. A tier's title has a context menu (rename, insert
// interval or point tier, remove). Every edit is a signal the panel turns into an undoable command.
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <QColor>
#include <QPixmap>
#include <QWidget>

#include "viewer/acoustic_rows.h"
#include "viewer/frame_geometry.h"
#include "viewer/label_document.h"

class QLineEdit;

namespace facecap::viewer {

class StudioContext;

// The colour of the strip under the curves for samples in `state` (the 3D view's StateColor,
// translucent): filled orange, edited magenta.
QColor StripColor(MarkerState state);

class TimelineTracks : public QWidget {
  Q_OBJECT

 public:
  explicit TimelineTracks(StudioContext* context, QWidget* parent = nullptr);

  // Take time ↔ widget x (logical pixels) in the current view.
  double TimeToX(double t_s) const;
  double XToTime(double x) const;
  // Vertical centre of a row: "ruler", an audio channel's name, a tier name, "curves", "gaps";
  // -1 when no such row is shown.
  int RowCentre(const QString& row) const;
  // The view is the context's view range (shared with the graph pane): these set it.
  void SetView(double t0_s, double t1_s);
  void ResetView();
  // A proposed edit shown dashed over the curves (cleaning preview); empty positions clear it.
  void SetPreview(int marker, std::int64_t first, std::vector<Eigen::Vector3f> positions);
  // The tier (index into the tiers shown, -1 none) keyboard edits go to, and the cursor (take time)
  // where Enter adds a boundary or point.
  int selected_tier() const { return selected_tier_; }
  void SelectTier(int tier);
  int TierRow(const QString& name) const;  // index of the shown tier of that name, -1 none
  double cursor_s() const { return cursor_s_; }
  void SetCursor(double t_s);
  // Praat's Alt+Left/Right: the selection becomes the previous/next interval of the selected
  // tier (from the one holding the cursor) and the cursor moves to its start. False at the ends.
  bool SelectNeighbourInterval(int step);
  void ZoomToSelection();  // Ctrl+N; nothing without a selection
  void Zoom(double factor);  // around the view's centre: 0.5 = in (Ctrl+I), 2 = out (Ctrl+O)
  void ReloadTake();  // a new take or edited samples: recompute cached overviews

  QSize sizeHint() const override { return {900, 320}; }
  QSize minimumSizeHint() const override { return {300, 160}; }

 signals:
  void FrameRequested(std::int64_t frame);
  // On release of a dragged boundary (take time).
  void BoundaryMoved(const QString& tier, int index, double t_s);
  void LabelEdited(const QString& tier, int index, const QString& label);
  // The other label edits, asked for by keys and menus (tiers by name, indices in the file's
  // tier, times in take time); `point` chooses a point tier for TierInserted.
  void BoundaryAdded(const QString& tier, double t_s);
  void BoundaryRemoved(const QString& tier, int index);
  void TierInserted(int file_position, const QString& name, bool point);
  void TierRemoved(const QString& tier);
  void TierRenamed(const QString& tier, const QString& new_name);
  void PointAdded(const QString& tier, double t_s, const QString& label);
  void PointRemoved(const QString& tier, int index);
  void PointMoved(const QString& tier, int index, double t_s);
  void PointLabelEdited(const QString& tier, int index, const QString& label);
  void PlaySelectionRequested();  // Tab

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void keyPressEvent(QKeyEvent* event) override;
  void contextMenuEvent(QContextMenuEvent* event) override;
  bool event(QEvent* event) override;  // Tab, and the tracks' keys before the window's shortcuts

 private:
  // One painted row; a new kind (a spectrogram, say) is a Kind, a case in Layout and PaintContent.
  struct Row {
    enum Kind { kRuler, kAudio, kSpectrogram, kIntensity, kTier, kCurves, kGaps } kind;
    QString name;
    int top = 0, height = 0;
    int index = 0;  // audio channel or tier index
  };
  struct Hit {
    int tier = -1;      // index into tiers_
    int interval = -1;  // index into that tier's intervals (its points in a point tier)
    bool operator==(const Hit&) const = default;
  };

  void Layout();
  void FollowViewRange();  // the context's view range changed
  const Row* RowAt(int y) const;
  // The boundary (right edge of an interval) within a few pixels of x in tier row `tier`.
  Hit BoundaryNear(int tier, double x) const;
  Hit IntervalAt(int tier, double x) const;
  Hit PointNear(int tier, double x) const;
  // Edits by key or menu on the selected tier (timeline_tiers.cpp).
  void AddAtCursor();
  void RemoveSelected();
  void ShowTierMenu(int tier, const QPoint& global_pos);
  void EditText(const Row& row, const Hit& hit, bool point);  // the in-place label editor
  void PaintPoints(QPainter& p, const Row& row);
  void PaintSelection(QPainter& p);
  void Scrub(double x);
  void PaintRuler(QPainter& p, const Row& row);
  void PaintAudio(QPainter& p, const Row& row);
  void PaintSpectrogram(QPainter& p, const Row& row);  // under the speech: Praat's spectrogram
  void PaintIntensity(QPainter& p, const Row& row);    // and intensity (viewer/acoustic_rows.h)
  void PaintTier(QPainter& p, const Row& row);
  void PaintCurves(QPainter& p, const Row& row);
  void PaintGaps(QPainter& p, const Row& row);
  double duration_s() const;
  // Everything but the frame cursor is drawn into cache_ and redrawn only when it changes, so
  // playback repaints one line over a pixmap even for an hour-long take.
  void Invalidate();
  void PaintContent(QPainter& p);

  StudioContext* context_;
  std::vector<Row> rows_;
  std::vector<TakeLabels::Tier> tiers_;
  double view_t0_ = 0.0, view_t1_ = 1.0;
  static constexpr int kLeft = 84;  // row titles
  static constexpr double kGrabPixels = 5.0;  // how near a boundary or point a click takes it

  // Interaction state.
  bool scrubbing_ = false;
  Hit drag_;
  double drag_t_ = 0.0;
  QLineEdit* editor_ = nullptr;
  Hit editing_;
  bool editing_point_ = false;
  // The editor ignores the Return that ends it, so it reaches the tracks next: not an Enter.
  bool swallow_return_ = false;
  int selected_tier_ = -1;
  double cursor_s_ = -1.0;  // < 0: no cursor yet
  Hit selected_boundary_, selected_point_;
  Hit point_drag_;
  bool selecting_ = false;  // dragging a time selection in the ruler, audio or acoustic rows
  double select_anchor_s_ = 0.0;
  double press_x_ = 0.0;

  // Cached per take: missing markers per frame (overview row).
  std::vector<std::uint16_t> missing_per_frame_;
  int preview_marker_ = -1;
  std::int64_t preview_first_ = 0;
  std::vector<Eigen::Vector3f> preview_;
  QPixmap cache_;
  bool cache_valid_ = false;
  AcousticRowsCache acoustics_;  // the spectrogram and intensity of the current view
};

}  // namespace facecap::viewer
