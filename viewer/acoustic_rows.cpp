#include "viewer/acoustic_rows.h"

#include <algorithm>
#include <cmath>

#include <QPainter>
#include <QPainterPath>

namespace facecap::viewer {
namespace {

const QColor kBackground(36, 38, 44);
const QColor kIntensityColour(235, 200, 40);  // Praat's yellow

std::vector<double> ColumnTimes(double t0_s, double t1_s, int columns) {
  std::vector<double> times(static_cast<std::size_t>(std::max(columns, 0)));
  const double step = (t1_s - t0_s) / std::max(columns, 1);
  for (int c = 0; c < columns; ++c) times[c] = t0_s + (c + 0.5) * step;
  return times;
}

}  // namespace

QImage SpectrogramImage(const SpeechPcm& speech, double t0_s, double t1_s, QSize size,
                        const SpectrogramDisplay& display) {
  QImage image(size.expandedTo(QSize(1, 1)), QImage::Format_RGB32);
  image.fill(kBackground);
  if (speech.samples.empty() || !(t1_s > t0_s) || speech.rate_hz <= 0) return image;
  const std::vector<double> times = ColumnTimes(t0_s, t1_s, image.width());
  const core::Spectra spectra = core::SpectraAt(speech.samples, speech.rate_hz, speech.start_s, times, display.analysis);
  if (spectra.bins < 2) return image;
  // Pre-emphasis per bin (Praat raises each octave above 1 kHz by this much, and lowers below).
  std::vector<float> emphasis(static_cast<std::size_t>(spectra.bins), 0.0f);
  for (int k = 1; k < spectra.bins; ++k)
    emphasis[k] = static_cast<float>(display.preemphasis_db_per_octave * std::log2(k * spectra.bin_hz / 1000.0));
  float top = -1e30f;
  for (std::size_t t = 0; t < times.size(); ++t)
    for (int k = 1; k < spectra.bins; ++k) {
      const float value = spectra.At(t, k) + emphasis[k];
      if (std::isfinite(value)) top = std::max(top, value);
    }
  const int height = image.height();
  for (int x = 0; x < image.width(); ++x) {
    if (std::isnan(spectra.At(x, 0))) continue;
    for (int y = 0; y < height; ++y) {
      const double f = (1.0 - (y + 0.5) / height) * display.analysis.max_frequency_hz;
      const double position = std::clamp(f / spectra.bin_hz, 0.0, spectra.bins - 1.0);
      const int k = std::min(static_cast<int>(position), spectra.bins - 2);
      const double frac = position - k;  // linear between the two nearest bins
      const double value =
          (1.0 - frac) * (spectra.At(x, k) + emphasis[k]) + frac * (spectra.At(x, k + 1) + emphasis[k + 1]);
      // Black at the maximum, white at dynamic_range_db below it (Praat's grey scale).
      const double darkness = std::clamp((value - (top - display.dynamic_range_db)) / display.dynamic_range_db, 0.0, 1.0);
      const int grey = static_cast<int>(std::lround(255.0 * (1.0 - darkness)));
      image.setPixel(x, y, qRgb(grey, grey, grey));
    }
  }
  return image;
}

std::vector<float> IntensityColumns(const SpeechPcm& speech, double t0_s, double t1_s, int columns,
                                    const core::IntensityOptions& options) {
  if (speech.samples.empty() || !(t1_s > t0_s) || speech.rate_hz <= 0 || columns <= 0)
    return std::vector<float>(static_cast<std::size_t>(std::max(columns, 0)), NAN);
  return core::IntensityAt(speech.samples, speech.rate_hz, speech.start_s, ColumnTimes(t0_s, t1_s, columns), options);
}

void PaintIntensity(QPainter& painter, const QRect& area, const std::vector<float>& db, double min_db, double max_db) {
  painter.save();
  painter.setClipRect(area);
  painter.setRenderHint(QPainter::Antialiasing, true);
  const double columns = std::max<double>(1.0, static_cast<double>(db.size()));
  QPainterPath path;
  bool drawing = false;
  for (std::size_t c = 0; c < db.size(); ++c) {
    if (std::isnan(db[c])) {
      drawing = false;
      continue;
    }
    const double x = area.left() + (c + 0.5) * area.width() / columns;
    const double level = std::clamp((db[c] - min_db) / (max_db - min_db), 0.0, 1.0);
    const double y = area.bottom() - level * (area.height() - 1);
    if (drawing) path.lineTo(x, y);
    else path.moveTo(x, y);
    drawing = true;
  }
  painter.setPen(QPen(kIntensityColour, 1.5));
  painter.drawPath(path);
  painter.setPen(QColor(160, 150, 90));
  painter.drawText(area.adjusted(2, 0, -4, 0), Qt::AlignRight | Qt::AlignTop, QString("%1 dB").arg(max_db, 0, 'f', 0));
  painter.drawText(area.adjusted(2, 0, -4, 0), Qt::AlignRight | Qt::AlignBottom, QString("%1 dB").arg(min_db, 0, 'f', 0));
  painter.restore();
}

const QImage& AcousticRowsCache::Spectrogram(const std::shared_ptr<const SpeechPcm>& speech, double t0_s, double t1_s,
                                             QSize size) {
  const Key key{speech, t0_s, t1_s, size.width(), size.height()};
  if (!(key == spectrogram_key_) || spectrogram_.isNull()) {
    spectrogram_ = speech ? SpectrogramImage(*speech, t0_s, t1_s, size) : QImage();
    spectrogram_key_ = key;
  }
  return spectrogram_;
}

const std::vector<float>& AcousticRowsCache::Intensity(const std::shared_ptr<const SpeechPcm>& speech, double t0_s,
                                                       double t1_s, int columns) {
  const Key key{speech, t0_s, t1_s, columns, 0};
  if (!(key == intensity_key_) || intensity_.size() != static_cast<std::size_t>(std::max(columns, 0))) {
    intensity_ = speech ? IntensityColumns(*speech, t0_s, t1_s, columns) : std::vector<float>(std::max(columns, 0), NAN);
    intensity_key_ = key;
  }
  return intensity_;
}

}  // namespace facecap::viewer
