#include "viewer/rmse_chart.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <QPainter>
#include <QPainterPath>

namespace facecap::viewer {

RmseChart::RmseChart(QWidget* parent) : QWidget(parent) {
  setObjectName("rmse_chart");
  setMinimumHeight(130);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
}

void RmseChart::Clear() {
  data_.clear();
  shown_.clear();
  update();
}

void RmseChart::AddPoint(const QString& emotion, int component, int iteration, double train_rmse, double heldout_rmse) {
  const bool new_emotion = data_.find(emotion) == data_.end();
  Series& s = data_[emotion][component];
  if (!s.points.empty() && s.points.back().iteration == iteration) s.points.pop_back();
  s.points.push_back({iteration, train_rmse, heldout_rmse});
  if (shown_.isEmpty()) shown_ = emotion;
  if (new_emotion) emit EmotionAdded(emotion);
  if (emotion == shown_) update();
}

void RmseChart::MarkFinished(const QString& emotion, int component, int kept_iteration) {
  Series& s = data_[emotion][component];
  s.finished = true;
  s.kept_iteration = kept_iteration;
  if (emotion == shown_) update();
}

void RmseChart::ShowEmotion(const QString& emotion) {
  shown_ = emotion;
  update();
}

QStringList RmseChart::emotions() const {
  QStringList out;
  for (const auto& [emotion, _] : data_) out << emotion;
  return out;
}

int RmseChart::point_count() const {
  int n = 0;
  for (const auto& [emotion, _] : data_) n += point_count(emotion);
  return n;
}

int RmseChart::point_count(const QString& emotion) const {
  const auto it = data_.find(emotion);
  if (it == data_.end()) return 0;
  int n = 0;
  for (const auto& [_, s] : it->second) n += static_cast<int>(s.points.size());
  return n;
}

int RmseChart::series_count() const {
  int n = 0;
  for (const auto& [_, components] : data_) n += static_cast<int>(components.size());
  return n;
}

const RmseChart::Series* RmseChart::series(const QString& emotion, int component) const {
  const auto it = data_.find(emotion);
  if (it == data_.end()) return nullptr;
  const auto s = it->second.find(component);
  return s == it->second.end() ? nullptr : &s->second;
}

void RmseChart::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing);
  p.fillRect(rect(), QColor(250, 250, 250));
  const QRectF plot = QRectF(rect()).adjusted(52, 20, -12, -28);
  p.setPen(QColor(120, 120, 120));
  p.drawRect(plot);
  const auto it = data_.find(shown_);
  if (it == data_.end() || it->second.empty()) {
    p.drawText(plot, Qt::AlignCenter, "train (solid) and held-out (dashed) RMSE per iteration appear here while training");
    return;
  }
  int max_iteration = 1;
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (const auto& [_, s] : it->second)
    for (const Point& point : s.points) {
      max_iteration = std::max(max_iteration, point.iteration);
      for (double v : {point.train, point.heldout})
        if (v > 0 && std::isfinite(v)) {
          lo = std::min(lo, v);
          hi = std::max(hi, v);
        }
    }
  if (!(hi > 0)) return;
  double log_lo = std::floor(std::log10(lo)), log_hi = std::ceil(std::log10(hi));
  if (log_hi <= log_lo) log_hi = log_lo + 1;
  auto x_of = [&](double iteration) { return plot.left() + plot.width() * iteration / max_iteration; };
  auto y_of = [&](double v) {
    const double l = std::log10(std::max(v, std::pow(10.0, log_lo)));
    return plot.bottom() - plot.height() * (l - log_lo) / (log_hi - log_lo);
  };
  // Axes: decades on y, iterations on x.
  p.setFont(QFont(font().family(), 8));
  for (double d = log_lo; d <= log_hi; d += 1) {
    const double y = y_of(std::pow(10.0, d));
    p.setPen(QColor(225, 225, 225));
    p.drawLine(QPointF(plot.left(), y), QPointF(plot.right(), y));
    p.setPen(QColor(90, 90, 90));
    p.drawText(QRectF(0, y - 8, plot.left() - 4, 16), Qt::AlignRight | Qt::AlignVCenter, QString::number(std::pow(10.0, d), 'g', 3));
  }
  const int step = std::max(1, max_iteration / 8);
  for (int i = 0; i <= max_iteration; i += step)
    p.drawText(QRectF(x_of(i) - 20, plot.bottom() + 2, 40, 14), Qt::AlignHCenter | Qt::AlignTop, QString::number(i));
  p.drawText(QRectF(plot.left(), plot.bottom() + 13, plot.width(), 14), Qt::AlignHCenter,
             QString("%1: iteration (RMSE in score units, log scale)").arg(shown_));
  const int components = static_cast<int>(it->second.size());
  for (const auto& [k, s] : it->second) {
    const QColor colour = QColor::fromHsvF(std::fmod(0.62 + 0.61803 * k, 1.0), 0.75, 0.8);
    for (int which = 0; which < 2; ++which) {
      QPainterPath path;
      for (std::size_t i = 0; i < s.points.size(); ++i) {
        const QPointF q(x_of(s.points[i].iteration), y_of(which == 0 ? s.points[i].train : s.points[i].heldout));
        i == 0 ? path.moveTo(q) : path.lineTo(q);
      }
      p.setPen(QPen(colour, 1.5, which == 0 ? Qt::SolidLine : Qt::DashLine));
      p.setBrush(Qt::NoBrush);
      p.drawPath(path);
    }
    for (const Point& point : s.points)
      if (s.finished && point.iteration == s.kept_iteration) {
        p.setBrush(colour);
        p.drawEllipse(QPointF(x_of(point.iteration), y_of(point.heldout)), 3.5, 3.5);
      }
  }
  p.setPen(QColor(60, 60, 60));
  p.drawText(QRectF(plot.left(), 2, plot.width(), 16), Qt::AlignTop | Qt::AlignRight,
             QString("%1 components · solid train · dashed held-out · dot kept").arg(components));
}

}  // namespace facecap::viewer
