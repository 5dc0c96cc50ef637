#pragma once
// The prep summary's per-take head-residual plot: the RMS (mm) of prep's reference-marker fit in
// every frame of one take (prep::RunHeadFrame's head_residual_mm), with its median and 95th
// percentile; frames without a valid fit are gaps (red ticks). QPainter only.
#include <vector>

#include <QString>
#include <QWidget>

namespace facecap::viewer {

class ResidualPlot : public QWidget {
  Q_OBJECT

 public:
  explicit ResidualPlot(QWidget* parent = nullptr);
  // `residual_mm` per frame (NaN = no valid fit) at `rate_hz`.
  void SetResiduals(const QString& take, std::vector<double> residual_mm, double rate_hz);
  void SetMessage(const QString& message);  // instead of a plot ("computing…", errors)
  const QString& take() const { return take_; }
  const std::vector<double>& residuals() const { return residuals_; }
  double median_mm() const { return median_; }
  double p95_mm() const { return p95_; }
  int invalid_frames() const { return invalid_; }
  QSize sizeHint() const override { return {420, 140}; }

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  QString take_, message_;
  std::vector<double> residuals_;
  double rate_hz_ = 60.0, median_ = 0.0, p95_ = 0.0, max_ = 0.0;
  int invalid_ = 0;
};

}  // namespace facecap::viewer
