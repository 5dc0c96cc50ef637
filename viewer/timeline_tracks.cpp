#include "viewer/timeline_tracks.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <QLineEdit>
#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QWheelEvent>

#include "viewer/marker_scene.h"
#include "viewer/studio_context.h"

namespace facecap::viewer {

namespace {

constexpr int kRulerHeight = 20, kAudioHeight = 44, kTierHeight = 24, kCurvesHeight = 84, kGapsHeight = 14;
constexpr double kGrabPixels = 5.0;

const QColor kCurveColors[3] = {QColor(230, 80, 80), QColor(70, 190, 90), QColor(80, 130, 240)};

}  // namespace

TimelineTracks::TimelineTracks(StudioContext* context, QWidget* parent) : QWidget(parent), context_(context) {
  setObjectName("timeline_tracks");
  setMouseTracking(true);
  setFocusPolicy(Qt::ClickFocus);
  setAutoFillBackground(false);
  connect(context_, &StudioContext::TakeOpened, this, [this] {
    ReloadTake();
    FollowViewRange();
  });
  connect(context_, &StudioContext::ViewRangeChanged, this, &TimelineTracks::FollowViewRange);
  connect(context_, &StudioContext::TakeClosed, this, &TimelineTracks::ReloadTake);
  connect(context_, &StudioContext::TakeEdited, this, &TimelineTracks::ReloadTake);
  connect(context_, &StudioContext::HeadFrameReady, this, &TimelineTracks::Invalidate);
  connect(context_, &StudioContext::LabelsEdited, this, [this] {
    Layout();
    Invalidate();
  });
  connect(context_, &StudioContext::FrameChanged, this, qOverload<>(&QWidget::update));
  connect(context_, &StudioContext::MarkerSelected, this, &TimelineTracks::Invalidate);
  connect(context_, &StudioContext::CoordinatesChanged, this, &TimelineTracks::Invalidate);
}

void TimelineTracks::Invalidate() {
  cache_valid_ = false;
  update();
}

double TimelineTracks::duration_s() const { return context_->take() ? context_->take()->lab.duration_s() : 1.0; }

void TimelineTracks::ReloadTake() {
  missing_per_frame_.clear();
  preview_.clear();
  if (const TakeData* take = context_->take()) {
    missing_per_frame_.assign(static_cast<std::size_t>(take->frames()), 0);
    for (std::int64_t f = 0; f < take->frames(); ++f) {
      std::uint16_t missing = 0;
      for (int m = 0; m < take->lab.marker_count(); ++m) missing += !take->lab.IsPresent(f, m);
      missing_per_frame_[f] = missing;
    }
  }
  Layout();
  Invalidate();
}

void TimelineTracks::SetView(double t0_s, double t1_s) { context_->SetViewRange(t0_s, t1_s); }

void TimelineTracks::FollowViewRange() {
  const StudioContext::TimeRange& range = context_->view_range();
  view_t0_ = range.empty() ? 0.0 : range.t0_s;
  view_t1_ = range.empty() ? 1.0 : range.t1_s;
  Invalidate();
}

void TimelineTracks::ResetView() { SetView(0.0, duration_s()); }

void TimelineTracks::SetPreview(int marker, std::int64_t first, std::vector<Eigen::Vector3f> positions) {
  preview_marker_ = marker;
  preview_first_ = first;
  preview_ = std::move(positions);
  Invalidate();
}

double TimelineTracks::TimeToX(double t_s) const {
  return kLeft + (t_s - view_t0_) / (view_t1_ - view_t0_) * std::max(1, width() - kLeft - 4);
}

double TimelineTracks::XToTime(double x) const {
  return view_t0_ + (x - kLeft) / std::max(1, width() - kLeft - 4) * (view_t1_ - view_t0_);
}

void TimelineTracks::Layout() {
  rows_.clear();
  tiers_.clear();
  int y = 0;
  auto add = [&](Row::Kind kind, const QString& name, int height, int index = 0) {
    rows_.push_back({kind, name, y, height, index});
    y += height;
  };
  add(Row::kRuler, "ruler", kRulerHeight);
  if (const TakeAudio* audio = context_->audio())
    for (int c = 0; c < static_cast<int>(audio->channels.size()); ++c)
      add(Row::kAudio, QString::fromStdString(audio->channels[c].name), kAudioHeight, c);
  if (const TakeLabels* labels = context_->labels()) {
    tiers_ = labels->Tiers();
    for (int t = 0; t < static_cast<int>(tiers_.size()); ++t)
      add(Row::kTier, QString::fromStdString(tiers_[t].name), kTierHeight, t);
  }
  add(Row::kCurves, "curves", kCurvesHeight);
  add(Row::kGaps, "gaps", kGapsHeight);
  setMinimumHeight(y + 2);
}

int TimelineTracks::RowCentre(const QString& name) const {
  for (const Row& row : rows_)
    if (row.name == name) return row.top + row.height / 2;
  return -1;
}

const TimelineTracks::Row* TimelineTracks::RowAt(int y) const {
  for (const Row& row : rows_)
    if (y >= row.top && y < row.top + row.height) return &row;
  return nullptr;
}

TimelineTracks::Hit TimelineTracks::BoundaryNear(int tier, double x) const {
  Hit best;
  if (tier < 0 || tier >= static_cast<int>(tiers_.size()) || !tiers_[tier].editable) return best;
  double best_distance = kGrabPixels;
  const auto& intervals = tiers_[tier].intervals;
  for (int i = 0; i + 1 < static_cast<int>(intervals.size()); ++i) {
    // Only boundaries between neighbours in the file can move (both sides are in this take).
    if (intervals[i + 1].index != intervals[i].index + 1) continue;
    const double d = std::abs(TimeToX(intervals[i].end_s) - x);
    if (d <= best_distance) {
      best_distance = d;
      best = {tier, i};
    }
  }
  return best;
}

TimelineTracks::Hit TimelineTracks::IntervalAt(int tier, double x) const {
  if (tier < 0 || tier >= static_cast<int>(tiers_.size())) return {};
  const double t = XToTime(x);
  const auto& intervals = tiers_[tier].intervals;
  for (int i = 0; i < static_cast<int>(intervals.size()); ++i)
    if (t >= intervals[i].start_s && t < intervals[i].end_s) return {tier, i};
  return {};
}

void TimelineTracks::Scrub(double x) {
  const TakeData* take = context_->take();
  if (!take) return;
  const double t = std::clamp(XToTime(x), 0.0, duration_s());
  emit FrameRequested(static_cast<std::int64_t>(std::floor(t * take->rate_hz() + 0.5)));
}

void TimelineTracks::mousePressEvent(QMouseEvent* event) {
  if (event->button() != Qt::LeftButton) return;
  const QPointF pos = event->position();
  const Row* row = RowAt(static_cast<int>(pos.y()));
  if (row && row->kind == Row::kTier) {
    const Hit hit = BoundaryNear(row->index, pos.x());
    if (hit.tier >= 0) {
      drag_ = hit;
      drag_t_ = tiers_[hit.tier].intervals[hit.interval].end_s;
      return;
    }
  }
  if (pos.x() >= kLeft) {
    scrubbing_ = true;
    Scrub(pos.x());
  }
}

void TimelineTracks::mouseMoveEvent(QMouseEvent* event) {
  const QPointF pos = event->position();
  if (drag_.tier >= 0) {
    // Preview only; the label file changes on release.
    const auto& intervals = tiers_[drag_.tier].intervals;
    drag_t_ = std::clamp(XToTime(pos.x()), intervals[drag_.interval].start_s + 0.001,
                         intervals[drag_.interval + 1].end_s - 0.001);
    Invalidate();
    return;
  }
  if (scrubbing_) {
    Scrub(pos.x());
    return;
  }
  const Row* row = RowAt(static_cast<int>(pos.y()));
  const bool over_boundary = row && row->kind == Row::kTier && BoundaryNear(row->index, pos.x()).tier >= 0;
  setCursor(over_boundary ? Qt::SizeHorCursor : Qt::ArrowCursor);
}

void TimelineTracks::mouseReleaseEvent(QMouseEvent* event) {
  if (event->button() != Qt::LeftButton) return;
  if (drag_.tier >= 0) {
    const Hit hit = drag_;
    drag_ = {};
    const auto& interval = tiers_[hit.tier].intervals[hit.interval];
    emit BoundaryMoved(QString::fromStdString(tiers_[hit.tier].name), interval.index, drag_t_);
    Invalidate();
    return;
  }
  scrubbing_ = false;
}

void TimelineTracks::mouseDoubleClickEvent(QMouseEvent* event) {
  const QPointF pos = event->position();
  const Row* row = RowAt(static_cast<int>(pos.y()));
  if (!row || row->kind != Row::kTier || !tiers_[row->index].editable) return;
  const Hit hit = IntervalAt(row->index, pos.x());
  if (hit.tier < 0) return;
  const auto& interval = tiers_[hit.tier].intervals[hit.interval];
  editing_ = hit;
  if (!editor_) {
    editor_ = new QLineEdit(this);
    editor_->setObjectName("label_editor");
    connect(editor_, &QLineEdit::editingFinished, this, [this] {
      if (editing_.tier < 0 || !editor_->isVisible()) return;
      const Hit hit_now = editing_;
      editing_ = {};
      editor_->hide();
      const auto& edited = tiers_[hit_now.tier].intervals[hit_now.interval];
      if (editor_->text().toStdString() != edited.label)
        emit LabelEdited(QString::fromStdString(tiers_[hit_now.tier].name), edited.index, editor_->text());
    });
  }
  const int x0 = static_cast<int>(std::max<double>(kLeft, TimeToX(interval.start_s)));
  const int x1 = static_cast<int>(std::min<double>(width(), TimeToX(interval.end_s)));
  editor_->setGeometry(x0, row->top, std::max(60, x1 - x0), row->height);
  editor_->setText(QString::fromStdString(interval.label));
  editor_->show();
  editor_->setFocus();
  editor_->selectAll();
}

void TimelineTracks::wheelEvent(QWheelEvent* event) {
  const double steps = event->angleDelta().y() / 120.0;
  const double span = view_t1_ - view_t0_;
  if (event->modifiers() & Qt::ShiftModifier) {
    SetView(view_t0_ - steps * 0.1 * span, view_t1_ - steps * 0.1 * span);
  } else {
    const double anchor = XToTime(event->position().x());
    const double factor = std::pow(0.8, steps);
    SetView(anchor - (anchor - view_t0_) * factor, anchor + (view_t1_ - anchor) * factor);
  }
  event->accept();
}

void TimelineTracks::paintEvent(QPaintEvent*) {
  const qreal ratio = devicePixelRatioF();
  if (!cache_valid_ || cache_.size() != size() * ratio) {
    cache_ = QPixmap(size() * ratio);
    cache_.setDevicePixelRatio(ratio);
    QPainter content(&cache_);
    PaintContent(content);
    cache_valid_ = true;
  }
  QPainter p(this);
  p.drawPixmap(0, 0, cache_);
  if (const TakeData* take = context_->take()) {
    const double x = TimeToX(context_->frame() / take->rate_hz());
    p.setPen(QPen(QColor(255, 230, 90), 1.5));
    p.drawLine(QPointF(x, 0), QPointF(x, height()));
  }
}

void TimelineTracks::PaintContent(QPainter& p) {
  p.fillRect(rect(), QColor(32, 34, 40));
  if (rows_.empty()) Layout();
  for (const Row& row : rows_) {
    p.save();
    p.setClipRect(QRect(0, row.top, width(), row.height));
    p.fillRect(QRect(0, row.top, kLeft - 2, row.height), QColor(44, 47, 55));
    p.setPen(QColor(190, 195, 205));
    p.drawText(QRect(4, row.top, kLeft - 8, row.height), Qt::AlignVCenter | Qt::AlignLeft, row.name);
    p.setClipRect(QRect(kLeft, row.top, width() - kLeft, row.height));
    switch (row.kind) {
      case Row::kRuler: PaintRuler(p, row); break;
      case Row::kAudio: PaintAudio(p, row); break;
      case Row::kTier: PaintTier(p, row); break;
      case Row::kCurves: PaintCurves(p, row); break;
      case Row::kGaps: PaintGaps(p, row); break;
    }
    p.restore();
    p.setPen(QColor(55, 58, 66));
    p.drawLine(0, row.top + row.height - 1, width(), row.top + row.height - 1);
  }
  if (!context_->take()) {
    p.setPen(QColor(150, 150, 160));
    p.drawText(rect(), Qt::AlignCenter, "Open a take from the session browser");
  }
}

void TimelineTracks::PaintRuler(QPainter& p, const Row& row) {
  const double span = view_t1_ - view_t0_;
  // A tick step of 1, 2 or 5 × 10^k seconds giving ticks about 80 px apart.
  const double raw = span * 80.0 / std::max(1, width() - kLeft);
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = power;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * power >= raw) {
      step = m * power;
      break;
    }
  p.setPen(QColor(150, 155, 165));
  for (double t = std::ceil(view_t0_ / step) * step; t <= view_t1_; t += step) {
    const double x = TimeToX(t);
    p.drawLine(QPointF(x, row.top + row.height - 6), QPointF(x, row.top + row.height));
    p.drawText(QPointF(x + 2, row.top + 13), QString::number(t, 'f', step < 0.1 ? 2 : step < 1 ? 1 : 0) + " s");
  }
}

void TimelineTracks::PaintAudio(QPainter& p, const Row& row) {
  const TakeAudio* audio = context_->audio();
  if (!audio || row.index >= static_cast<int>(audio->channels.size())) return;
  const Envelope& envelope = audio->channels[row.index];
  // Scaled to the channel's own peak so quiet speech is still visible.
  float peak = 1e-6f;
  for (std::size_t k = 0; k < envelope.min.size(); ++k) peak = std::max({peak, -envelope.min[k], envelope.max[k]});
  const double mid = row.top + row.height / 2.0, half = row.height / 2.0 - 2;
  p.setPen(row.index == 0 ? QColor(120, 190, 240) : QColor(150, 150, 170));
  for (int x = kLeft; x < width(); ++x) {
    const auto [lo, hi] = envelope.Range(XToTime(x), XToTime(x + 1));
    p.drawLine(QPointF(x, mid - hi / peak * half), QPointF(x, mid - lo / peak * half));
  }
}

void TimelineTracks::PaintTier(QPainter& p, const Row& row) {
  const auto& tier = tiers_[row.index];
  const QColor fill = tier.editable ? QColor(52, 58, 72) : QColor(46, 50, 58);
  for (int i = 0; i < static_cast<int>(tier.intervals.size()); ++i) {
    const auto& interval = tier.intervals[i];
    double start = interval.start_s, end = interval.end_s;
    if (drag_.tier == row.index && drag_.interval == i) end = drag_t_;
    if (drag_.tier == row.index && drag_.interval == i - 1) start = drag_t_;
    const double x0 = TimeToX(start), x1 = TimeToX(end);
    if (x1 < kLeft || x0 > width()) continue;
    const QRectF box(x0, row.top + 2, x1 - x0, row.height - 4);
    if (!interval.label.empty() && interval.label != "sil" && interval.label != "_") p.fillRect(box, fill);
    p.setPen(QColor(215, 220, 230));
    p.drawText(box, Qt::AlignCenter, QString::fromStdString(interval.label));
    p.setPen(QPen(tier.editable ? QColor(240, 170, 70) : QColor(120, 120, 130), drag_.tier == row.index && drag_.interval == i ? 2.5 : 1));
    p.drawLine(QPointF(x1, row.top), QPointF(x1, row.top + row.height));
  }
}

QColor StripColor(MarkerState state) {
  const auto rgb = StateColor(state, false);
  return QColor(rgb[0], rgb[1], rgb[2], 90);  // translucent: the curves stay readable over it
}

void TimelineTracks::PaintCurves(QPainter& p, const Row& row) {
  const TakeData* take = context_->take();
  const int marker = context_->selected_marker();
  if (!take || marker < 0) {
    p.setPen(QColor(130, 130, 140));
    p.drawText(QRect(kLeft + 6, row.top, width() - kLeft, row.height), Qt::AlignVCenter, "Pick a marker in the 3D view to see its x, y, z");
    return;
  }
  const core::Take& source = context_->coordinates() == CoordinateFrame::kHead && take->HasHead() ? *take->head : take->lab;
  const double rate = take->rate_hz();
  // Gaps (missing) red, filled orange, edited magenta, behind the curves.
  for (const auto& run : MissingRuns(source, marker))
    p.fillRect(QRectF(TimeToX(run.first / rate), row.top, std::max(1.0, TimeToX(run.end() / rate) - TimeToX(run.first / rate)), row.height),
               QColor(160, 40, 40, 110));
  for (MarkerState state : {MarkerState::kFilled, MarkerState::kEdited})
    for (const auto& run : StateRuns(take->lab, marker, state))
      p.fillRect(QRectF(TimeToX(run.first / rate), row.top + row.height - 6,
                        std::max(1.0, TimeToX(run.end() / rate) - TimeToX(run.first / rate)), 6),
                 StripColor(state));
  const std::int64_t f0 = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(view_t0_ * rate)));
  const std::int64_t f1 = std::min<std::int64_t>(take->frames(), static_cast<std::int64_t>(std::ceil(view_t1_ * rate)) + 1);
  // One scale (mm per pixel) for x, y and z, each centred on its own mid-range, so the curves
  // show how far each coordinate really moves (a still coordinate stays flat, not noise blown up).
  float lo[3], hi[3];
  float range = 1e-3f;
  for (int c = 0; c < 3; ++c) {
    lo[c] = std::numeric_limits<float>::infinity();
    hi[c] = -lo[c];
    for (std::int64_t f = f0; f < f1; ++f)
      if (const float v = source.positions(f, 3 * marker + c); std::isfinite(v)) {
        lo[c] = std::min(lo[c], v);
        hi[c] = std::max(hi[c], v);
      }
    for (std::size_t k = 0; k < (preview_marker_ == marker ? preview_.size() : 0); ++k) {
      lo[c] = std::min(lo[c], preview_[k][c]);
      hi[c] = std::max(hi[c], preview_[k][c]);
    }
    if (hi[c] >= lo[c]) range = std::max(range, hi[c] - lo[c]);
  }
  for (int c = 0; c < 3; ++c) {
    if (!(hi[c] >= lo[c])) continue;
    const float mid = 0.5f * (lo[c] + hi[c]);
    auto y_of = [&](float v) { return row.top + row.height / 2.0 - (row.height - 6) * (v - mid) / range; };
    QPainterPath path;
    bool pen_down = false;
    // One vertex per pixel column (min/max when many frames share a column) keeps a one-hour take
    // as cheap to draw as a short one.
    const double frames_per_px = (view_t1_ - view_t0_) * rate / std::max(1, width() - kLeft);
    if (frames_per_px <= 1.0) {
      for (std::int64_t f = f0; f < f1; ++f) {
        const float v = source.positions(f, 3 * marker + c);
        if (!std::isfinite(v)) {
          pen_down = false;
          continue;
        }
        const QPointF point(TimeToX(f / rate), y_of(v));
        pen_down ? path.lineTo(point) : path.moveTo(point);
        pen_down = true;
      }
    } else {
      for (int x = kLeft; x < width(); ++x) {
        const auto a = std::max<std::int64_t>(f0, static_cast<std::int64_t>(XToTime(x) * rate));
        const auto b = std::min<std::int64_t>(f1, static_cast<std::int64_t>(XToTime(x + 1) * rate) + 1);
        float cmin = std::numeric_limits<float>::infinity(), cmax = -cmin;
        for (std::int64_t f = a; f < b; ++f)
          if (const float v = source.positions(f, 3 * marker + c); std::isfinite(v)) {
            cmin = std::min(cmin, v);
            cmax = std::max(cmax, v);
          }
        if (!(cmax >= cmin)) {
          pen_down = false;
          continue;
        }
        pen_down ? path.lineTo(x, y_of(cmin)) : path.moveTo(x, y_of(cmin));
        path.lineTo(x, y_of(cmax));
        pen_down = true;
      }
    }
    p.setPen(QPen(kCurveColors[c], 1.2));
    p.drawPath(path);
    if (preview_marker_ == marker && !preview_.empty()) {
      QPainterPath preview;
      for (std::size_t k = 0; k < preview_.size(); ++k) {
        const QPointF point(TimeToX((preview_first_ + static_cast<std::int64_t>(k)) / rate), y_of(preview_[k][c]));
        k == 0 ? preview.moveTo(point) : preview.lineTo(point);
      }
      p.setPen(QPen(kCurveColors[c].lighter(140), 2.0, Qt::DashLine));
      p.drawPath(preview);
    }
  }
  p.setPen(QColor(200, 200, 210));
  p.drawText(QRect(kLeft + 4, row.top, 400, 14), Qt::AlignLeft | Qt::AlignTop,
             QString("%1  x y z (full height %2 mm)").arg(QString::fromStdString(take->lab.marker_names[marker])).arg(range, 0, 'f', 1));
}

void TimelineTracks::PaintGaps(QPainter& p, const Row& row) {
  const TakeData* take = context_->take();
  if (!take || missing_per_frame_.empty()) return;
  const double rate = take->rate_hz();
  const int markers = std::max(1, take->lab.marker_count());
  for (int x = kLeft; x < width(); ++x) {
    const auto a = std::max<std::int64_t>(0, static_cast<std::int64_t>(XToTime(x) * rate));
    const auto b = std::min<std::int64_t>(take->frames(), static_cast<std::int64_t>(XToTime(x + 1) * rate) + 1);
    int worst = 0;
    for (std::int64_t f = a; f < b; ++f) worst = std::max<int>(worst, missing_per_frame_[f]);
    if (worst == 0) continue;
    const int alpha = 80 + 175 * worst / markers;
    p.fillRect(QRectF(x, row.top + 2, 1, row.height - 4), QColor(220, 60, 60, std::min(alpha, 255)));
  }
}

}  // namespace facecap::viewer
