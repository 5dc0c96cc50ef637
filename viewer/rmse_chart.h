#pragma once
// The training panel's live chart: train (solid) and held-out (dashed) RMSE per solver iteration,
// one colour per PCA component, for one emotion at a time (log y axis: components' scores differ
// by orders of magnitude). Plain QPainter; points arrive on the UI thread as the fits report them.
#include <map>
#include <vector>

#include <QString>
#include <QStringList>
#include <QWidget>

namespace facecap::viewer {

class RmseChart : public QWidget {
  Q_OBJECT

 public:
  struct Point {
    int iteration = 0;
    double train = 0.0, heldout = 0.0;
  };
  struct Series {
    std::vector<Point> points;
    bool finished = false;
    int kept_iteration = -1;  // the iteration the fit kept (marked with a dot)
  };

  explicit RmseChart(QWidget* parent = nullptr);

  void Clear();
  // Appends a point to (emotion, component); a repeated iteration replaces the last point.
  void AddPoint(const QString& emotion, int component, int iteration, double train_rmse, double heldout_rmse);
  void MarkFinished(const QString& emotion, int component, int kept_iteration);
  // The emotion drawn (the first one that reported, until chosen).
  void ShowEmotion(const QString& emotion);
  const QString& shown_emotion() const { return shown_; }
  QStringList emotions() const;

  int point_count() const;                                  // over every emotion and component
  int point_count(const QString& emotion) const;
  int series_count() const;
  const Series* series(const QString& emotion, int component) const;

  QSize sizeHint() const override { return {420, 220}; }

 signals:
  void EmotionAdded(const QString& emotion);

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  std::map<QString, std::map<int, Series>> data_;
  QString shown_;
};

}  // namespace facecap::viewer
