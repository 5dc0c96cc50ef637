// GraphPlots: the graph pane's painted plots, their scales, readouts and mouse (graph_pane.h).
#include <algorithm>
#include <cmath>
#include <limits>

#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QWheelEvent>

#include "viewer/graph_pane.h"
#include "viewer/studio_context.h"
#include "viewer/timeline_tracks.h"

namespace facecap::viewer {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDragPixels = 3.0;
constexpr int kReadoutHeight = 15, kStripHeight = 3;

const QColor kBackground(30, 32, 38), kPlotBackground(38, 41, 48), kGrid(58, 62, 72), kText(200, 204, 214);

}  // namespace

QColor GraphPlots::ColorOf(int shown_index) {
  // Away from the state colours (missing red, filled orange, edited magenta) the strips use.
  static const QColor kColors[] = {QColor(90, 170, 255), QColor(120, 215, 120), QColor(240, 220, 90),
                                   QColor(90, 220, 220),  QColor(190, 150, 255), QColor(235, 235, 235),
                                   QColor(160, 190, 110), QColor(130, 140, 250)};
  return kColors[static_cast<std::size_t>(shown_index) % std::size(kColors)];
}

GraphPlots::GraphPlots(StudioContext* context, QWidget* parent) : QWidget(parent), context_(context), hover_time_s_(kNaN) {
  setObjectName("graph_plots");
  setMouseTracking(true);
  setFocusPolicy(Qt::ClickFocus);
  for (auto signal : {&StudioContext::TakeOpened, &StudioContext::TakeClosed, &StudioContext::TakeEdited,
                      &StudioContext::HeadFrameReady, &StudioContext::CoordinatesChanged})
    connect(context_, signal, this, &GraphPlots::ReloadSeries);
  connect(context_, &StudioContext::ViewRangeChanged, this, &GraphPlots::InvalidateTraces);
  connect(context_, &StudioContext::TimeSelectionChanged, this, qOverload<>(&QWidget::update));
  connect(context_, &StudioContext::FrameChanged, this, qOverload<>(&QWidget::update));
}

void GraphPlots::SetMarkers(std::vector<int> markers) {
  if (markers == markers_) return;
  markers_ = std::move(markers);
  ReloadSeries();
}

void GraphPlots::ReloadSeries() {
  const TakeData* take = context_->take();
  // Rows of another take's markers are dropped (the pane puts its own back by name).
  std::erase_if(markers_, [take](int m) { return !take || m < 0 || m >= take->lab.marker_count(); });
  series_valid_ = false;
  InvalidateTraces();
}

void GraphPlots::EnsureSeries() const {
  if (series_valid_) return;
  series_valid_ = true;
  series_.clear();
  if (const TakeData* take = context_->take())
    for (int m : markers_) series_.push_back(ComputeMarkerSeries(*take, m, context_->coordinates()));
}

const MarkerSeries& GraphPlots::Series(int shown_index) const {
  EnsureSeries();
  return series_[static_cast<std::size_t>(shown_index)];
}

void GraphPlots::InvalidateTraces() {
  traces_valid_ = false;
  update();
  // Shown, the auto limits follow at once (the pane's scale boxes show them); hidden, when shown.
  if (isVisible()) emit ScalesChanged();
}

void GraphPlots::showEvent(QShowEvent* event) {
  QWidget::showEvent(event);
  emit ScalesChanged();
}

void GraphPlots::resizeEvent(QResizeEvent* event) {
  QWidget::resizeEvent(event);
  InvalidateTraces();
}

int GraphPlots::Columns() const { return std::max(1, width() - kLeft - kRight); }

double GraphPlots::TimeToX(double t_s) const {
  const auto& range = context_->view_range();
  if (range.empty()) return kLeft;
  return kLeft + (t_s - range.t0_s) / (range.t1_s - range.t0_s) * Columns();
}

double GraphPlots::XToTime(double x) const {
  const auto& range = context_->view_range();
  if (range.empty()) return 0.0;
  return range.t0_s + (x - kLeft) / Columns() * (range.t1_s - range.t0_s);
}

QRect GraphPlots::PlotRect(GraphAxis axis) const {
  int shown = 0, index = -1;
  for (int a = 0; a < kGraphAxisCount; ++a) {
    if (a == static_cast<int>(axis) && axes_[a].shown) index = shown;
    shown += axes_[a].shown;
  }
  if (index < 0) return {};
  const int available = height() - kTimeAxis - kGap * (shown - 1);
  const int each = std::max(20, available / shown);
  return QRect(kLeft, index * (each + kGap), Columns(), each);
}

void GraphPlots::EnsureTraces() const {
  if (traces_valid_) return;
  traces_valid_ = true;
  EnsureSeries();
  const auto& range = context_->view_range();
  traces_.assign(series_.size(), {});
  for (std::size_t i = 0; i < series_.size(); ++i)
    for (int a = 0; a < kGraphAxisCount; ++a)
      if (!range.empty()) traces_[i][a] = ComputeTrace(series_[i], static_cast<GraphAxis>(a), range.t0_s, range.t1_s, Columns());
  for (int a = 0; a < kGraphAxisCount; ++a) {
    Axis& axis = axes_[a];
    if (axis.fixed) {
      axis.lo = axis.fixed_lo;
      axis.hi = axis.fixed_hi;
      continue;
    }
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& traces : traces_)
      if (const auto limits = traces[a].Limits()) {
        lo = std::min<double>(lo, limits->first);
        hi = std::max<double>(hi, limits->second);
      }
    if (!(hi >= lo)) {
      lo = 0.0;
      hi = 1.0;
    }
    // A still coordinate gets a 1 mm window, not its noise blown up to the full height.
    if (hi - lo < 1.0) {
      const double mid = 0.5 * (lo + hi);
      lo = mid - 0.5;
      hi = mid + 0.5;
    }
    const double margin = 0.05 * (hi - lo);
    axis.lo = lo - margin;
    axis.hi = hi + margin;
  }
}

void GraphPlots::SetAxisShown(GraphAxis axis, bool shown) {
  axes_[static_cast<int>(axis)].shown = shown;
  update();
}

void GraphPlots::SetAutoScale(GraphAxis axis) {
  axes_[static_cast<int>(axis)].fixed = false;
  InvalidateTraces();
}

bool GraphPlots::SetFixedScale(GraphAxis axis, double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) return false;
  Axis& a = axes_[static_cast<int>(axis)];
  a.fixed = true;
  a.fixed_lo = lo;
  a.fixed_hi = hi;
  InvalidateTraces();
  return true;
}

void GraphPlots::LockScale(GraphAxis axis) {
  EnsureTraces();
  const Axis& a = axes_[static_cast<int>(axis)];
  SetFixedScale(axis, a.lo, a.hi);
}

std::pair<double, double> GraphPlots::ScaleLimits(GraphAxis axis) const {
  EnsureTraces();
  const Axis& a = axes_[static_cast<int>(axis)];
  return {a.lo, a.hi};
}

const GraphTrace& GraphPlots::Trace(GraphAxis axis, int shown_index) const {
  EnsureTraces();
  return traces_[static_cast<std::size_t>(shown_index)][static_cast<int>(axis)];
}

std::int64_t GraphPlots::FrameAt(double t_s) const {
  const TakeData* take = context_->take();
  if (!take || take->frames() == 0) return 0;
  return std::clamp<std::int64_t>(std::llround(t_s * take->rate_hz()), 0, take->frames() - 1);
}

QString GraphPlots::CursorValue(GraphAxis axis, int shown_index) const {
  EnsureSeries();
  if (shown_index < 0 || shown_index >= static_cast<int>(series_.size())) return {};
  return QString::fromStdString(FormatGraphValue(series_[shown_index].ValueAt(axis, context_->frame())));
}

QString GraphPlots::HoverValue(GraphAxis axis, int shown_index) const {
  EnsureSeries();
  if (std::isnan(hover_time_s_) || shown_index < 0 || shown_index >= static_cast<int>(series_.size())) return {};
  return QString::fromStdString(FormatGraphValue(series_[shown_index].ValueAt(axis, FrameAt(hover_time_s_))));
}

double GraphPlots::ValueToY(GraphAxis axis, const QRect& plot, double value) const {
  const Axis& a = axes_[static_cast<int>(axis)];
  const double top = plot.top() + kReadoutHeight, bottom = plot.bottom() - 2;
  return bottom - (value - a.lo) / (a.hi - a.lo) * (bottom - top);
}

void GraphPlots::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), kBackground);
  const TakeData* take = context_->take();
  if (!take) {
    p.setPen(kText);
    p.drawText(rect(), Qt::AlignCenter, "Open a take to plot its markers");
    return;
  }
  EnsureTraces();
  // One size smaller than the window's: the numbers and readouts of four plots fit.
  QFont small = p.font();
  small.setPointSizeF(std::max(6.0, small.pointSizeF() - 1.0));
  p.setFont(small);
  for (int a = 0; a < kGraphAxisCount; ++a) {
    const QRect plot = PlotRect(static_cast<GraphAxis>(a));
    if (!plot.isEmpty()) PaintPlot(p, static_cast<GraphAxis>(a), plot);
  }
  PaintTimeAxis(p);
  if (markers_.empty()) {
    p.setPen(kText);
    p.drawText(rect().adjusted(kLeft, 0, 0, -kTimeAxis), Qt::AlignCenter, "Pick a marker in the 3D view, or add one above");
  }
}

void GraphPlots::PaintPlot(QPainter& p, GraphAxis axis, const QRect& plot) const {
  const Axis& scale = axes_[static_cast<int>(axis)];
  p.fillRect(plot, kPlotBackground);
  const auto& selection = context_->time_selection();
  if (!selection.empty()) {
    const double x0 = std::max<double>(plot.left(), TimeToX(selection.t0_s));
    const double x1 = std::min<double>(plot.right() + 1, TimeToX(selection.t1_s));
    if (x1 > x0) p.fillRect(QRectF(x0, plot.top(), x1 - x0, plot.height()), QColor(120, 160, 230, 60));
  }
  // Value axis: grid lines and numbers, about one per 22 px (at least three).
  double step = 1.0;
  const auto ticks = NiceTicks(scale.lo, scale.hi, std::max(3, (plot.height() - kReadoutHeight) / 22), &step);
  const int decimals = step >= 1.0 ? 0 : std::min(3, static_cast<int>(std::ceil(-std::log10(step))));
  for (double v : ticks) {
    const double y = ValueToY(axis, plot, v);
    if (y < plot.top() + kReadoutHeight - 1 || y > plot.bottom()) continue;
    p.setPen(kGrid);
    p.drawLine(QPointF(plot.left(), y), QPointF(plot.right(), y));
    p.setPen(kText);
    p.drawLine(QPointF(plot.left() - 4, y), QPointF(plot.left(), y));
    p.drawText(QRectF(0, y - 8, plot.left() - 6, 16), Qt::AlignRight | Qt::AlignVCenter, QString::number(v, 'f', decimals));
  }
  p.save();
  p.translate(10, plot.center().y());
  p.rotate(-90);
  // The unit and "fixed" go first when a short plot has no room for them.
  QString title = QString("%1 (%2)%3").arg(ToString(axis), UnitOf(axis), scale.fixed ? ", fixed" : "");
  if (p.fontMetrics().horizontalAdvance(title) > plot.height()) title = QString("%1 (%2)").arg(ToString(axis), UnitOf(axis));
  if (p.fontMetrics().horizontalAdvance(title) > plot.height()) title = ToString(axis);
  p.drawText(QRectF(-plot.height() / 2.0, -8, plot.height(), 16), Qt::AlignCenter, title);
  p.restore();
  p.setPen(kGrid);
  p.drawRect(plot.adjusted(0, 0, -1, -1));

  p.save();
  p.setClipRect(plot);
  // The state strips per marker along the bottom: missing red, filled orange, edited magenta.
  for (std::size_t i = 0; i < traces_.size(); ++i) {
    const GraphTrace& trace = traces_[i][static_cast<int>(axis)];
    const double y = plot.bottom() - kStripHeight * (static_cast<double>(i) + 1);
    for (const ColumnRun& run : trace.runs) {
      const QColor colour = run.state == MarkerState::kMissing ? QColor(200, 50, 50, 170) : StripColor(run.state);
      p.fillRect(QRectF(plot.left() + run.first, y, run.end - run.first, kStripHeight), colour);
    }
  }
  // The first marker (the selected one) drawn last, on top.
  for (std::size_t i = traces_.size(); i-- > 0;) {
    const GraphTrace& trace = traces_[i][static_cast<int>(axis)];
    QPainterPath path;
    for (std::size_t k = 0, piece = 0; k < trace.points.size(); ++k) {
      const QPointF point(plot.left() + trace.points[k].x, ValueToY(axis, plot, trace.points[k].value));
      if (piece < trace.piece_starts.size() && trace.piece_starts[piece] == k) {
        path.moveTo(point);
        ++piece;
        // A lone sample (between two gaps) is still seen.
        const bool alone = (piece < trace.piece_starts.size() ? trace.piece_starts[piece] : trace.points.size()) == k + 1;
        if (alone) path.lineTo(point + QPointF(1, 0));
      } else {
        path.lineTo(point);
      }
    }
    // 1 px pens: a wider one goes through Qt's stroker, which took 8 s a paint for two markers'
    // envelopes of an hour (bench_viewer BM_GraphPaintHour; 8 ms with these).
    p.setPen(QPen(ColorOf(static_cast<int>(i)), 1.0));
    p.drawPath(path);
  }
  // The current frame, and the mouse's time.
  const double cursor_x = TimeToX(context_->time_s());
  p.setPen(QPen(QColor(250, 210, 60), 1.2));
  p.drawLine(QPointF(cursor_x, plot.top()), QPointF(cursor_x, plot.bottom()));
  if (!std::isnan(hover_time_s_)) {
    const double x = TimeToX(hover_time_s_);
    p.setPen(QPen(QColor(220, 220, 230, 160), 1.0, Qt::DashLine));
    p.drawLine(QPointF(x, plot.top()), QPointF(x, plot.bottom()));
  }
  p.restore();
  PaintReadout(p, axis, plot);
}

void GraphPlots::PaintReadout(QPainter& p, GraphAxis axis, const QRect& plot) const {
  // At the current frame on the left, at the mouse on the right: "■ name value" per marker.
  const TakeData* take = context_->take();
  const QFontMetrics metrics(p.font());
  auto draw_values = [&](double x, bool hover) {
    p.setPen(kText);
    const QString lead = hover ? QString("@ %1 s").arg(hover_time_s_, 0, 'f', 3) : QString("frame %1").arg(context_->frame());
    p.drawText(QPointF(x, plot.top() + 12), lead);
    x += metrics.horizontalAdvance(lead) + 8;
    for (int i = 0; i < static_cast<int>(markers_.size()); ++i) {
      const QString value = hover ? HoverValue(axis, i) : CursorValue(axis, i);
      const QString text = QString::fromStdString(take->lab.marker_names[markers_[i]]) + " " + value;
      p.fillRect(QRectF(x, plot.top() + 4, 8, 8), ColorOf(i));
      p.setPen(kText);
      p.drawText(QPointF(x + 11, plot.top() + 12), text);
      x += 11 + metrics.horizontalAdvance(text) + 10;
    }
    return x;
  };
  const double end = draw_values(plot.left() + 4, false);
  if (!std::isnan(hover_time_s_)) {
    // Right-aligned when it fits, else after the cursor's values.
    double width = metrics.horizontalAdvance(QString("@ %1 s").arg(hover_time_s_, 0, 'f', 3)) + 8;
    for (int i = 0; i < static_cast<int>(markers_.size()); ++i)
      width += 21 + metrics.horizontalAdvance(QString::fromStdString(take->lab.marker_names[markers_[i]]) + " " + HoverValue(axis, i));
    draw_values(std::max(end + 16, plot.right() - width), true);
  }
}

void GraphPlots::PaintTimeAxis(QPainter& p) const {
  const auto& range = context_->view_range();
  if (range.empty()) return;
  const int y = height() - kTimeAxis;
  double step = 1.0;
  const auto ticks = NiceTicks(range.t0_s, range.t1_s, std::max(2, Columns() / 90), &step);
  const int decimals = step >= 1.0 ? 0 : std::min(3, static_cast<int>(std::ceil(-std::log10(step))));
  p.setPen(kText);
  p.drawLine(QPointF(kLeft, y), QPointF(kLeft + Columns(), y));
  for (double t : ticks) {
    const double x = TimeToX(t);
    p.drawLine(QPointF(x, y), QPointF(x, y + 4));
    p.drawText(QRectF(x - 40, y + 4, 80, kTimeAxis - 4), Qt::AlignHCenter | Qt::AlignTop, QString::number(t, 'f', decimals) + " s");
  }
}

bool GraphPlots::InPlots(double x, double y) const {
  if (x < kLeft || x > kLeft + Columns()) return false;
  for (int a = 0; a < kGraphAxisCount; ++a)
    if (PlotRect(static_cast<GraphAxis>(a)).contains(QPoint(static_cast<int>(x), static_cast<int>(y)))) return true;
  return false;
}

void GraphPlots::mousePressEvent(QMouseEvent* event) {
  if (event->button() != Qt::LeftButton || !context_->take() || !InPlots(event->position().x(), event->position().y())) {
    QWidget::mousePressEvent(event);
    return;
  }
  pressed_ = true;
  dragging_ = false;
  press_x_ = event->position().x();
}

void GraphPlots::mouseMoveEvent(QMouseEvent* event) {
  const double x = std::clamp<double>(event->position().x(), kLeft, kLeft + Columns());
  hover_time_s_ = context_->take() && InPlots(event->position().x(), event->position().y()) ? XToTime(x) : kNaN;
  // Our own pressed_ rather than event->buttons(): synthesised moves need not carry the button.
  if (pressed_ && (dragging_ || std::abs(x - press_x_) >= kDragPixels)) {
    dragging_ = true;
    context_->SetTimeSelection(XToTime(press_x_), XToTime(x));
  }
  update();
}

void GraphPlots::mouseReleaseEvent(QMouseEvent* event) {
  if (!pressed_ || event->button() != Qt::LeftButton) return;
  pressed_ = false;
  const double x = std::clamp<double>(event->position().x(), kLeft, kLeft + Columns());
  if (dragging_ || std::abs(x - press_x_) >= kDragPixels) {
    dragging_ = false;
    context_->SetTimeSelection(XToTime(press_x_), XToTime(x));
    const auto& selection = context_->time_selection();
    const TakeData* take = context_->take();
    if (selection.empty() || !take) return;
    // The frames whose times lie inside the selection.
    const double rate = take->rate_hz();
    const auto first = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil(selection.t0_s * rate - 1e-9)), 0, take->frames());
    const auto end = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(selection.t1_s * rate + 1e-9)) + 1, 0, take->frames());
    if (end > first) emit RangeSelected(first, end);
    return;
  }
  context_->SetFrame(FrameAt(XToTime(x)));
}

void GraphPlots::leaveEvent(QEvent* event) {
  hover_time_s_ = kNaN;
  update();
  QWidget::leaveEvent(event);
}

void GraphPlots::wheelEvent(QWheelEvent* event) {
  const auto& range = context_->view_range();
  if (!context_->take() || range.empty() || event->angleDelta().y() == 0) {
    event->ignore();
    return;
  }
  const double span = range.t1_s - range.t0_s;
  const double notches = event->angleDelta().y() / 120.0;
  if (event->modifiers() & Qt::ShiftModifier) {
    // Pan by a tenth of the view per notch, as the timeline does.
    const double shift = -0.1 * span * notches;
    context_->SetViewRange(range.t0_s + shift, range.t1_s + shift);
  } else {
    // Zoom around the time under the mouse: it stays where it is.
    const double t = XToTime(std::clamp<double>(event->position().x(), kLeft, kLeft + Columns()));
    const double factor = std::pow(0.8, notches);
    context_->SetViewRange(t - (t - range.t0_s) * factor, t + (range.t1_s - t) * factor);
  }
  event->accept();
}

}  // namespace facecap::viewer
