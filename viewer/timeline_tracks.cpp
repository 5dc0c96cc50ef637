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

constexpr int kRulerHeight = 20, kAudioHeight = 44, kSpectrogramHeight = 96, kIntensityHeight = 36, kTierHeight = 24,
              kCurvesHeight = 84, kGapsHeight = 14;

const QColor kCurveColors[3] = {QColor(230, 80, 80), QColor(70, 190, 90), QColor(80, 130, 240)};

}  // namespace

TimelineTracks::TimelineTracks(StudioContext* context, QWidget* parent) : QWidget(parent), context_(context) {
  setObjectName("timeline_tracks");
  setMouseTracking(true);
  setFocusPolicy(Qt::StrongFocus);  // the label keys (Enter, Alt+arrows, Ctrl+N…) need focus
  setAutoFillBackground(false);
  connect(context_, &StudioContext::TakeOpened, this, [this] {
    ReloadTake();
    FollowViewRange();
  });
  connect(context_, &StudioContext::ViewRangeChanged, this, &TimelineTracks::FollowViewRange);
  connect(context_, &StudioContext::TimeSelectionChanged, this, &TimelineTracks::Invalidate);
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
  // The selected tier stays selected by name through edits (by place when it was renamed).
  const std::string selected_name = selected_tier_ >= 0 && selected_tier_ < static_cast<int>(tiers_.size()) ? tiers_[selected_tier_].name : "";
  const int selected_before = selected_tier_;
  selected_boundary_ = selected_point_ = {};  // their indices may have moved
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
  // Under the waveform, as in Praat's editors: the speech channel's spectrogram and intensity.
  if (const TakeAudio* audio = context_->audio(); audio && audio->speech && !audio->speech->samples.empty()) {
    add(Row::kSpectrogram, "spectrogram", kSpectrogramHeight);
    add(Row::kIntensity, "intensity", kIntensityHeight);
  }
  if (const TakeLabels* labels = context_->labels()) {
    tiers_ = labels->Tiers();
    for (int t = 0; t < static_cast<int>(tiers_.size()); ++t)
      add(Row::kTier, QString::fromStdString(tiers_[t].name), kTierHeight, t);
  }
  add(Row::kCurves, "curves", kCurvesHeight);
  add(Row::kGaps, "gaps", kGapsHeight);
  setMinimumHeight(y + 2);
  const int count = static_cast<int>(tiers_.size());
  selected_tier_ = -1;
  for (int t = 0; t < count; ++t)
    if (tiers_[t].name == selected_name) selected_tier_ = t;
  if (selected_tier_ < 0 && !selected_name.empty() && selected_before < count) selected_tier_ = selected_before;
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
  press_x_ = pos.x();
  const Row* row = RowAt(static_cast<int>(pos.y()));
  if (row && row->kind == Row::kTier) {
    SelectTier(row->index);
    if (pos.x() < kLeft) return;  // the title: selects the tier only
    const TakeLabels::Tier& tier = tiers_[row->index];
    if (tier.kind == core::TierKind::kPoint) {
      selected_point_ = PointNear(row->index, pos.x());
      if (selected_point_.tier >= 0) {
        point_drag_ = selected_point_;
        drag_t_ = tier.points[selected_point_.interval].t_s;
        Invalidate();
        return;
      }
    } else if (const Hit hit = BoundaryNear(row->index, pos.x()); hit.tier >= 0) {
      selected_boundary_ = hit;
      drag_ = hit;
      drag_t_ = tier.intervals[hit.interval].end_s;
      Invalidate();
      return;
    }
    // Inside the tier: the cursor goes there and the interval under it becomes the selection.
    selected_boundary_ = selected_point_ = {};
    Invalidate();
    SetCursor(XToTime(pos.x()));
    if (const Hit hit = IntervalAt(row->index, pos.x()); hit.tier >= 0)
      context_->SetTimeSelection(tier.intervals[hit.interval].start_s, tier.intervals[hit.interval].end_s);
    else
      context_->ClearTimeSelection();
    Scrub(pos.x());
    return;
  }
  if (pos.x() < kLeft) return;
  if (row && (row->kind == Row::kRuler || row->kind == Row::kAudio || row->kind == Row::kSpectrogram ||
              row->kind == Row::kIntensity)) {
    // A drag here selects a stretch of time; a click only moves the cursor.
    selecting_ = true;
    select_anchor_s_ = std::clamp(XToTime(pos.x()), 0.0, duration_s());
    SetCursor(select_anchor_s_);
  }
  scrubbing_ = true;
  Scrub(pos.x());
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
  if (point_drag_.tier >= 0) {
    drag_t_ = std::clamp(XToTime(pos.x()), 0.0, duration_s());
    Invalidate();
    return;
  }
  if (selecting_ && std::abs(pos.x() - press_x_) >= 3) {
    const double t = std::clamp(XToTime(pos.x()), 0.0, duration_s());
    context_->SetTimeSelection(std::min(t, select_anchor_s_), std::max(t, select_anchor_s_));
  }
  if (scrubbing_) {
    Scrub(pos.x());
    return;
  }
  const Row* row = RowAt(static_cast<int>(pos.y()));
  const bool over_boundary = row && row->kind == Row::kTier &&
                             (BoundaryNear(row->index, pos.x()).tier >= 0 || PointNear(row->index, pos.x()).tier >= 0);
  setCursor(over_boundary ? Qt::SizeHorCursor : Qt::ArrowCursor);
}

void TimelineTracks::mouseReleaseEvent(QMouseEvent* event) {
  if (event->button() != Qt::LeftButton) return;
  const bool moved = std::abs(event->position().x() - press_x_) >= 2;
  if (drag_.tier >= 0) {
    const Hit hit = drag_;
    drag_ = {};
    const auto& interval = tiers_[hit.tier].intervals[hit.interval];
    if (moved) emit BoundaryMoved(QString::fromStdString(tiers_[hit.tier].name), interval.index, drag_t_);
    Invalidate();
    return;
  }
  if (point_drag_.tier >= 0) {
    const Hit hit = point_drag_;
    point_drag_ = {};
    const auto& point = tiers_[hit.tier].points[hit.interval];
    if (moved) emit PointMoved(QString::fromStdString(tiers_[hit.tier].name), point.index, drag_t_);
    Invalidate();
    return;
  }
  if (selecting_ && !moved) context_->ClearTimeSelection();
  selecting_ = false;
  scrubbing_ = false;
}

void TimelineTracks::mouseDoubleClickEvent(QMouseEvent* event) {
  const QPointF pos = event->position();
  const Row* row = RowAt(static_cast<int>(pos.y()));
  if (!row || row->kind != Row::kTier || !tiers_[row->index].editable || pos.x() < kLeft) return;
  if (tiers_[row->index].kind == core::TierKind::kPoint) {
    if (const Hit hit = PointNear(row->index, pos.x()); hit.tier >= 0) EditText(*row, hit, true);
    return;
  }
  if (const Hit hit = IntervalAt(row->index, pos.x()); hit.tier >= 0) EditText(*row, hit, false);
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
  if (cursor_s_ >= 0.0 && context_->take()) {
    // Praat's cursor: where Enter adds a boundary; red and dashed so it is not the frame's line.
    const double x = TimeToX(cursor_s_);
    p.setPen(QPen(QColor(235, 70, 70), 1.0, Qt::DashLine));
    p.drawLine(QPointF(x, 0), QPointF(x, height()));
  }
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
    const bool selected = row.kind == Row::kTier && row.index == selected_tier_;
    p.fillRect(QRect(0, row.top, kLeft - 2, row.height), selected ? QColor(70, 82, 110) : QColor(44, 47, 55));
    p.setPen(QColor(190, 195, 205));
    p.drawText(QRect(4, row.top, kLeft - 8, row.height), Qt::AlignVCenter | Qt::AlignLeft, row.name);
    p.setClipRect(QRect(kLeft, row.top, width() - kLeft, row.height));
    switch (row.kind) {
      case Row::kRuler: PaintRuler(p, row); break;
      case Row::kAudio: PaintAudio(p, row); break;
      case Row::kSpectrogram: PaintSpectrogram(p, row); break;
      case Row::kIntensity: PaintIntensity(p, row); break;
      case Row::kTier: PaintTier(p, row); break;
      case Row::kCurves: PaintCurves(p, row); break;
      case Row::kGaps: PaintGaps(p, row); break;
    }
    p.restore();
    p.setPen(QColor(55, 58, 66));
    p.drawLine(0, row.top + row.height - 1, width(), row.top + row.height - 1);
  }
  PaintSelection(p);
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

void TimelineTracks::PaintSpectrogram(QPainter& p, const Row& row) {
  const TakeAudio* audio = context_->audio();
  if (!audio || !audio->speech || width() <= kLeft) return;
  const QImage& image =
      acoustics_.Spectrogram(audio->speech, view_t0_, view_t1_, QSize(width() - kLeft, row.height - 1));
  p.drawImage(QPoint(kLeft, row.top), image);
  p.setPen(QColor(120, 125, 135));
  p.drawText(QRect(kLeft + 4, row.top, 80, row.height - 2), Qt::AlignTop | Qt::AlignLeft, "5 kHz");
}

void TimelineTracks::PaintIntensity(QPainter& p, const Row& row) {
  const TakeAudio* audio = context_->audio();
  if (!audio || !audio->speech || width() <= kLeft) return;
  viewer::PaintIntensity(p, QRect(kLeft, row.top + 1, width() - kLeft, row.height - 3),
                         acoustics_.Intensity(audio->speech, view_t0_, view_t1_, width() - kLeft));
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
    p.setPen(QPen(kCurveColors[c], 1.0));  // 1 px: wider pens make Qt stroke the path, far slower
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
