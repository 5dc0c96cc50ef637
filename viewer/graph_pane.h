#pragma once
// The graph pane (issue 19, as QTM's and Nexus's graph windows): stacked plots of x, y, z (mm) and
// speed (mm/s) sharing one time axis, for the selected marker and the markers the user pins or
// adds, each in its own colour with a legend; a value axis per plot with auto (visible data plus
// a margin) or fixed limits; the values of every shown marker at the current frame and at the
// mouse; the context's view range (wheel zooms it, so the timeline follows, and the other way)
// and time selection (shaded; a drag selects, and the selection's frames go to whoever listens to
// RangeSelected — the cleaning panel's range in the studio); a click sets the frame.
// What is drawn comes from viewer/graph_series.h (Qt-free, tested on its own).
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <QColor>
#include <QStringList>
#include <QWidget>

#include "viewer/graph_series.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QPainter;

namespace facecap::viewer {

class StudioContext;

// The painted plots (graph_pane_plots.cpp); the pane around them holds the controls.
class GraphPlots : public QWidget {
  Q_OBJECT

 public:
  explicit GraphPlots(StudioContext* context, QWidget* parent = nullptr);

  // Rows of the open take's markers to plot, in legend order (the first one drawn last, on top).
  void SetMarkers(std::vector<int> markers);
  const std::vector<int>& markers() const { return markers_; }
  static QColor ColorOf(int shown_index);

  void SetAxisShown(GraphAxis axis, bool shown);
  bool axis_shown(GraphAxis axis) const { return axes_[static_cast<int>(axis)].shown; }
  // Auto: the visible data's limits with a 5 % margin, following the view and the data. Fixed:
  // these limits whatever the data do. Lock: fixed at the limits drawn now.
  void SetAutoScale(GraphAxis axis);
  // False (nothing changes) unless lo < hi, both finite.
  bool SetFixedScale(GraphAxis axis, double lo, double hi);
  void LockScale(GraphAxis axis);
  bool scale_fixed(GraphAxis axis) const { return axes_[static_cast<int>(axis)].fixed; }
  std::pair<double, double> ScaleLimits(GraphAxis axis) const;  // as drawn now

  // Take time ↔ widget x (logical pixels), over the context's view range.
  double TimeToX(double t_s) const;
  double XToTime(double x) const;
  // The plot's rectangle (empty when it is hidden).
  QRect PlotRect(GraphAxis axis) const;
  // The readouts: the value of shown marker `shown_index` along `axis` at the current frame, and
  // at the mouse's time while it hovers over the plots ("" otherwise), as printed.
  QString CursorValue(GraphAxis axis, int shown_index) const;
  QString HoverValue(GraphAxis axis, int shown_index) const;
  double hover_time_s() const { return hover_time_s_; }  // NaN when the mouse is not over the plots
  // What the curve of shown marker `shown_index` draws along `axis` now.
  const GraphTrace& Trace(GraphAxis axis, int shown_index) const;
  const MarkerSeries& Series(int shown_index) const;

  QSize sizeHint() const override { return {900, 420}; }
  QSize minimumSizeHint() const override { return {300, 140}; }

 signals:
  // A drag selected frames [first, end) (on release).
  void RangeSelected(qint64 first, qint64 end);
  void ScalesChanged();

 protected:
  void paintEvent(QPaintEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;
  void showEvent(QShowEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void leaveEvent(QEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;

 private:
  struct Axis {
    bool shown = true;
    bool fixed = false;
    double fixed_lo = 0.0, fixed_hi = 1.0;
    double lo = 0.0, hi = 1.0;  // as drawn (auto or fixed)
  };
  // Series and traces are computed when first needed (painted, read), so a hidden pane costs
  // nothing when takes open or the view changes.
  void ReloadSeries();       // the take, its samples or the frame of reference changed
  void InvalidateTraces();
  void EnsureSeries() const;
  void EnsureTraces() const;  // traces and auto limits for the view range and width
  int Columns() const;
  double ValueToY(GraphAxis axis, const QRect& plot, double value) const;
  void PaintPlot(QPainter& p, GraphAxis axis, const QRect& plot) const;
  void PaintTimeAxis(QPainter& p) const;
  void PaintReadout(QPainter& p, GraphAxis axis, const QRect& plot) const;
  bool InPlots(double x, double y) const;
  std::int64_t FrameAt(double t_s) const;

  StudioContext* context_;
  std::vector<int> markers_;
  mutable std::vector<MarkerSeries> series_;  // per shown marker
  mutable bool series_valid_ = false;
  mutable std::array<Axis, kGraphAxisCount> axes_;
  mutable std::vector<std::array<GraphTrace, kGraphAxisCount>> traces_;  // per shown marker
  mutable bool traces_valid_ = false;
  double hover_time_s_;
  bool pressed_ = false, dragging_ = false;
  double press_x_ = 0.0;
  static constexpr int kLeft = 66, kRight = 10, kTimeAxis = 22, kGap = 6;
};

// The pane: the plots with their controls (axes shown, markers pinned or added, scales) and the
// legend. Lives in the studio's Graph dock (View ▸ Graph).
class GraphPane : public QWidget {
  Q_OBJECT

 public:
  explicit GraphPane(StudioContext* context, QWidget* parent = nullptr);

  GraphPlots* plots() const { return plots_; }
  // Pins a marker by row / by name so it stays shown whatever is selected; false for an unknown
  // name or no take. Kept by name across takes.
  bool PinMarker(int marker);
  bool AddMarker(const QString& name);
  void ClearPinned();
  // The markers drawn: the selected one first (when there is one), then the pinned ones.
  const std::vector<int>& shown_markers() const { return plots_->markers(); }
  // The legend's entries, as shown (marker names in legend order).
  QStringList LegendNames() const;

 signals:
  void RangeSelected(qint64 first, qint64 end);

 private:
  void FillMarkerList();
  void UpdateShown();
  void ShowScale();  // the scale controls show the chosen axis's state
  GraphAxis ScaleAxis() const;

  StudioContext* context_;
  GraphPlots* plots_;
  std::vector<std::string> pinned_;
  QComboBox* marker_list_;
  QComboBox* scale_axis_;
  QCheckBox* scale_fixed_;
  QDoubleSpinBox* scale_min_;
  QDoubleSpinBox* scale_max_;
  QLabel* legend_;
  QLabel* scale_note_;
};

}  // namespace facecap::viewer
