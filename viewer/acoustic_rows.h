#pragma once
// The spectrogram and intensity rows under the timeline's waveform, drawn as Praat draws them in
// its sound and TextGrid editors: a grey-scale spectrogram (black at the view's maximum, white
// 50 dB below it, +6 dB per octave pre-emphasis above 1 kHz, 0–5 kHz) and the intensity contour
// (dB re 2·10⁻⁵ Pa) on a 50–100 dB scale. The analysis is core/speech/acoustics (Praat's
// algorithms); this file turns it into pixels, one analysis per pixel column of the view, and
// keeps the last image so a repaint for another reason (a new frame, a selected marker) costs
// nothing.
#include <memory>
#include <vector>

#include <QImage>
#include <QRect>

#include "core/speech/acoustics.h"
#include "viewer/waveform.h"

class QPainter;

namespace facecap::viewer {

struct SpectrogramDisplay {
  double dynamic_range_db = 50.0;  // Praat's "dynamic range"
  double preemphasis_db_per_octave = 6.0;
  core::SpectrogramOptions analysis;
};

// The spectrogram of take time [t0_s, t1_s) as a `size` image (one analysis per column; rows from
// max_frequency_hz at the top to 0 Hz). Columns outside the speech are the background colour.
QImage SpectrogramImage(const SpeechPcm& speech, double t0_s, double t1_s, QSize size,
                        const SpectrogramDisplay& display = {});

// The intensity (dB) at the centres of `columns` equal columns over take time [t0_s, t1_s); NaN
// where Praat's would be undefined.
std::vector<float> IntensityColumns(const SpeechPcm& speech, double t0_s, double t1_s, int columns,
                                    const core::IntensityOptions& options = {});

// Paints intensity columns into `area` on the fixed scale [min_db, max_db] with a scale label,
// breaking the line at undefined values.
void PaintIntensity(QPainter& painter, const QRect& area, const std::vector<float>& db, double min_db = 50.0,
                    double max_db = 100.0);

// The last spectrogram and intensity computed, reused while the speech, the view and the size are
// the same.
class AcousticRowsCache {
 public:
  const QImage& Spectrogram(const std::shared_ptr<const SpeechPcm>& speech, double t0_s, double t1_s, QSize size);
  const std::vector<float>& Intensity(const std::shared_ptr<const SpeechPcm>& speech, double t0_s, double t1_s,
                                      int columns);
  void Clear() { *this = AcousticRowsCache(); }

 private:
  struct Key {
    std::shared_ptr<const SpeechPcm> speech;  // held, so a new recording never reuses its address
    double t0_s = 0.0, t1_s = 0.0;
    int width = 0, height = 0;
    bool operator==(const Key&) const = default;
  };
  Key spectrogram_key_, intensity_key_;
  QImage spectrogram_;
  std::vector<float> intensity_;
};

}  // namespace facecap::viewer
