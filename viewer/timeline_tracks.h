#pragma once
// The timeline's tracks, painted: a time ruler, the audio channels' waveforms, the label tiers
// (boundaries draggable, labels editable by double-click), the selected marker's x/y/z curves
// with its gaps and filled/edited stretches, and an overview of missing markers. A click or drag
// elsewhere scrubs. Wheel zooms around the cursor, shift+wheel pans.
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <QColor>
#include <QPixmap>
#include <QWidget>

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
  void ReloadTake();  // a new take or edited samples: recompute cached overviews

  QSize sizeHint() const override { return {900, 320}; }
  QSize minimumSizeHint() const override { return {300, 160}; }

 signals:
  void FrameRequested(std::int64_t frame);
  // On release of a dragged boundary (take time).
  void BoundaryMoved(const QString& tier, int index, double t_s);
  void LabelEdited(const QString& tier, int index, const QString& label);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;

 private:
  struct Row {
    enum Kind { kRuler, kAudio, kTier, kCurves, kGaps } kind;
    QString name;
    int top = 0, height = 0;
    int index = 0;  // audio channel or tier index
  };
  struct Hit {
    int tier = -1;      // index into tiers_
    int interval = -1;  // index into that tier's intervals
  };

  void Layout();
  void FollowViewRange();  // the context's view range changed
  const Row* RowAt(int y) const;
  // The boundary (right edge of an interval) within a few pixels of x in tier row `tier`.
  Hit BoundaryNear(int tier, double x) const;
  Hit IntervalAt(int tier, double x) const;
  void Scrub(double x);
  void PaintRuler(QPainter& p, const Row& row);
  void PaintAudio(QPainter& p, const Row& row);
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

  // Interaction state.
  bool scrubbing_ = false;
  Hit drag_;
  double drag_t_ = 0.0;
  QLineEdit* editor_ = nullptr;
  Hit editing_;

  // Cached per take: missing markers per frame (overview row).
  std::vector<std::uint16_t> missing_per_frame_;
  int preview_marker_ = -1;
  std::int64_t preview_first_ = 0;
  std::vector<Eigen::Vector3f> preview_;
  QPixmap cache_;
  bool cache_valid_ = false;
};

}  // namespace facecap::viewer
