#include "viewer/residual_plot.h"

#include <algorithm>
#include <cmath>

#include <QPainter>
#include <QPainterPath>

namespace facecap::viewer {

ResidualPlot::ResidualPlot(QWidget* parent) : QWidget(parent) {
  setObjectName("head_residual_plot");
  setMinimumHeight(110);
  message_ = "select a take in the summary to plot its head-fit residual per frame";
}

void ResidualPlot::SetMessage(const QString& message) {
  message_ = message;
  residuals_.clear();
  update();
}

void ResidualPlot::SetResiduals(const QString& take, std::vector<double> residual_mm, double rate_hz) {
  take_ = take;
  message_.clear();
  residuals_ = std::move(residual_mm);
  rate_hz_ = rate_hz > 0 ? rate_hz : 60.0;
  std::vector<double> valid;
  for (double r : residuals_)
    if (std::isfinite(r)) valid.push_back(r);
  invalid_ = static_cast<int>(residuals_.size() - valid.size());
  std::sort(valid.begin(), valid.end());
  auto quantile = [&](double q) {
    if (valid.empty()) return 0.0;
    return valid[static_cast<std::size_t>(std::min<double>(valid.size() - 1, std::floor(q * (valid.size() - 1) + 0.5)))];
  };
  median_ = quantile(0.5);
  p95_ = quantile(0.95);
  max_ = valid.empty() ? 0.0 : valid.back();
  update();
}

void ResidualPlot::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing);
  p.fillRect(rect(), QColor(250, 250, 250));
  const QRectF plot = QRectF(rect()).adjusted(44, 18, -10, -18);
  p.setPen(QColor(120, 120, 120));
  p.drawRect(plot);
  p.setFont(QFont(font().family(), 8));
  if (!message_.isEmpty() || residuals_.empty()) {
    p.drawText(plot, Qt::AlignCenter | Qt::TextWordWrap, message_.isEmpty() ? QString("no frames") : message_);
    return;
  }
  const double top = std::max(max_ * 1.1, 1e-3);
  const double n = static_cast<double>(residuals_.size());
  auto x_of = [&](double f) { return plot.left() + plot.width() * f / std::max(1.0, n - 1); };
  auto y_of = [&](double v) { return plot.bottom() - plot.height() * std::min(v, top) / top; };
  for (double level : {median_, p95_}) {
    p.setPen(QPen(QColor(150, 150, 150), 1, Qt::DashLine));
    p.drawLine(QPointF(plot.left(), y_of(level)), QPointF(plot.right(), y_of(level)));
  }
  QPainterPath path;
  bool pen_down = false;
  for (std::size_t f = 0; f < residuals_.size(); ++f) {
    const double r = residuals_[f];
    if (!std::isfinite(r)) {
      pen_down = false;
      p.setPen(QColor(210, 60, 60));
      p.drawLine(QPointF(x_of(f), plot.bottom()), QPointF(x_of(f), plot.bottom() - 5));
      continue;
    }
    const QPointF q(x_of(f), y_of(r));
    pen_down ? path.lineTo(q) : path.moveTo(q);
    pen_down = true;
  }
  p.setPen(QPen(QColor(40, 110, 190), 1.2));
  p.drawPath(path);
  p.setPen(QColor(60, 60, 60));
  p.drawText(QRectF(0, plot.top() - 6, plot.left() - 4, 12), Qt::AlignRight | Qt::AlignVCenter, QString::number(top, 'g', 3));
  p.drawText(QRectF(0, plot.bottom() - 6, plot.left() - 4, 12), Qt::AlignRight | Qt::AlignVCenter, "0 mm");
  p.drawText(QRectF(plot.left(), 2, plot.width(), 14), Qt::AlignLeft,
             QString("%1 head-fit residual: median %2 · p95 %3 · max %4 mm · %5 frames unfit")
                 .arg(take_).arg(median_, 0, 'f', 3).arg(p95_, 0, 'f', 3).arg(max_, 0, 'f', 3).arg(invalid_));
  p.drawText(QRectF(plot.left(), plot.bottom() + 2, plot.width(), 14), Qt::AlignRight,
             QString("%1 s").arg(n / rate_hz_, 0, 'f', 2));
}

}  // namespace facecap::viewer
