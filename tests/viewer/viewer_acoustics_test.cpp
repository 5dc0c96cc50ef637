// The timeline's spectrogram and intensity rows (issue 19, "Labels: spectrogram and intensity
// under the waveform"): where a tone and a formant-like band land in the image, that silence is
// white and outside the speech is background, that the intensity columns are Praat's intensity at
// the column centres, and that the cache recomputes only when the view changes.
#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>

#include <QTest>
#include <QWidget>
#include <gtest/gtest.h>

#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/acoustic_rows.h"
#include "viewer/main_window.h"
#include "viewer/studio_context.h"
#include "viewer/timeline_tracks.h"

namespace facecap::test {
namespace {

using namespace facecap::viewer;

// `seconds` of a tone at `frequency_hz` from take time `start_s`, silent in [silent_from, silent_to).
std::shared_ptr<const SpeechPcm> ToneSpeech(double frequency_hz, double seconds, double start_s, double silent_from = 1e9,
                                            double silent_to = 1e9) {
  auto speech = std::make_shared<SpeechPcm>();
  speech->rate_hz = 16000;
  speech->start_s = start_s;
  speech->samples.resize(static_cast<std::size_t>(seconds * speech->rate_hz));
  for (std::size_t i = 0; i < speech->samples.size(); ++i) {
    const double t = start_s + i / speech->rate_hz;
    const bool silent = t >= silent_from && t < silent_to;
    speech->samples[i] = silent ? 0 : static_cast<std::int16_t>(std::lround(12000 * std::sin(2 * std::numbers::pi * frequency_hz * i / speech->rate_hz)));
  }
  return speech;
}

int Grey(const QImage& image, int x, int y) { return qGray(image.pixel(x, y)); }

TEST(AcousticRows, ATonesRowIsTheDarkestAndSilenceIsWhite) {
  const auto speech = ToneSpeech(2000.0, 2.0, 0.0, 1.0, 1.4);
  const QSize size(200, 100);  // 5 kHz over 100 rows: 50 Hz per row, 2 kHz at row 59.5 from the top
  const QImage image = SpectrogramImage(*speech, 0.0, 2.0, size);
  ASSERT_EQ(image.size(), size);
  for (int x : {20, 60, 170}) {  // columns in the tone (t = 0.21, 0.61, 1.71 s)
    int darkest = 0;
    for (int y = 0; y < size.height(); ++y)
      if (Grey(image, x, y) < Grey(image, x, darkest)) darkest = y;
    EXPECT_NEAR(darkest, 59.5, 1.0) << "column " << x;
    EXPECT_LT(Grey(image, x, darkest), 10);          // black at the view's maximum
    EXPECT_GT(Grey(image, x, 5), 200);               // 4.7 kHz: far below the 50 dB range
  }
  for (int y : {10, 59, 90}) EXPECT_EQ(Grey(image, 120, y), 255) << y;  // t = 1.21 s: silence is white
}

TEST(AcousticRows, OutsideTheSpeechIsBackgroundAndTimeFollowsTheTake) {
  // The recording starts at take time 0.5 s: the view [0, 2) has 50 columns of nothing first.
  const auto speech = ToneSpeech(1000.0, 1.0, 0.5);
  const QImage image = SpectrogramImage(*speech, 0.0, 2.0, QSize(200, 50));
  const QRgb background = image.pixel(10, 25);
  EXPECT_NE(qRed(background), qBlue(background));  // not a grey of the scale: the background colour
  EXPECT_EQ(image.pixel(10, 25), image.pixel(40, 10));
  EXPECT_NE(image.pixel(60, 40), background);            // t = 0.61 s: the tone
  EXPECT_EQ(image.pixel(190, 25), background);           // t = 1.91 s: after the recording
}

TEST(AcousticRows, IntensityColumnsArePraatsIntensityAtTheColumnCentres) {
  const auto speech = ToneSpeech(300.0, 2.0, 0.0, 1.0, 1.4);
  const std::vector<float> columns = IntensityColumns(*speech, 0.0, 2.0, 100);
  ASSERT_EQ(columns.size(), 100u);
  const double rms_pa = 12000.0 / 32768.0 / std::sqrt(2.0);
  EXPECT_NEAR(columns[30], 20.0 * std::log10(rms_pa / 2e-5), 0.05);  // t = 0.61 s
  EXPECT_LT(columns[60], 0.0f);                                      // t = 1.21 s, silence
  EXPECT_TRUE(std::isnan(columns[0]));                                // t = 0.01 s: the window leaves the sound
  const std::vector<double> centre = {0.61};
  EXPECT_FLOAT_EQ(columns[30], core::IntensityAt(speech->samples, 16000, 0.0, centre)[0]);
}

TEST(AcousticRows, TheCacheRecomputesOnlyForAnotherViewOrRecording) {
  const auto speech = ToneSpeech(1000.0, 1.0, 0.0);
  AcousticRowsCache cache;
  const QImage& first = cache.Spectrogram(speech, 0.0, 1.0, QSize(80, 40));
  const qint64 key = first.cacheKey();
  EXPECT_EQ(cache.Spectrogram(speech, 0.0, 1.0, QSize(80, 40)).cacheKey(), key);
  EXPECT_NE(cache.Spectrogram(speech, 0.0, 0.5, QSize(80, 40)).cacheKey(), key);
  const auto other = ToneSpeech(1000.0, 1.0, 0.0);
  const qint64 zoomed = cache.Spectrogram(speech, 0.0, 0.5, QSize(80, 40)).cacheKey();
  EXPECT_NE(cache.Spectrogram(other, 0.0, 0.5, QSize(80, 40)).cacheKey(), zoomed);
  const std::vector<float>& intensity = cache.Intensity(speech, 0.0, 1.0, 80);
  EXPECT_EQ(intensity.size(), 80u);
  EXPECT_EQ(&cache.Intensity(speech, 0.0, 1.0, 80), &intensity);
}

// In the studio: a take with speech shows both rows under the waveform, the spectrogram is dark
// where the actor speaks and white in the silence before, and a drag in it selects time.
TEST(AcousticRows, TheTimelineShowsThemUnderTheSpeech) {
  TempDir dir;
  const auto session = SimulateSession(dir / "session", 1, {core::Emotion::kNeutral});
  auto window = ShownWindow();
  ASSERT_TRUE(OpenSessionAndTake(*window, session, FirstTake(session)));
  auto* tracks = window->findChild<TimelineTracks*>("timeline_tracks");
  ASSERT_NE(tracks, nullptr);
  const int speech = tracks->RowCentre("speech"), spectrogram = tracks->RowCentre("spectrogram"),
            intensity = tracks->RowCentre("intensity"), phones = tracks->RowCentre("phones");
  ASSERT_GT(speech, 0);
  EXPECT_GT(spectrogram, speech);
  EXPECT_GT(intensity, spectrogram);
  EXPECT_GT(phones, intensity);
  const viewer::TakeLabels* labels = window->context()->labels();
  ASSERT_NE(labels, nullptr);
  // The first and last phones of the utterance, in take time (the tiers' first interval is the
  // silence before the speech).
  const auto tiers = labels->Tiers();
  const auto& tier = *std::find_if(tiers.begin(), tiers.end(), [](const auto& t) { return t.name == "phones"; });
  const double speech_start = tier.intervals.at(1).start_s, speech_end = tier.intervals.at(tier.intervals.size() - 2).end_s;
  const QImage shot = tracks->grab().toImage();
  const double scale = shot.width() / static_cast<double>(tracks->width());
  auto darkest_in_column = [&](double t) {
    const int x = static_cast<int>(tracks->TimeToX(t) * scale);
    int darkest = 255;
    for (int y = static_cast<int>((spectrogram - 40) * scale); y < static_cast<int>((spectrogram + 40) * scale); ++y)
      darkest = std::min(darkest, qGray(shot.pixel(x, y)));
    return darkest;
  };
  // Speech has its stops, pauses and fricatives (lighter), but a good share of it is dark.
  int dark_columns = 0, columns = 0;
  for (double t = speech_start + 0.05; t < speech_end - 0.05; t += 0.05, ++columns) dark_columns += darkest_in_column(t) < 90;
  EXPECT_GT(dark_columns, columns / 3) << "speech shows dark formant bands";
  EXPECT_GT(darkest_in_column(speech_start * 0.5), 200) << "the silence before the speech is white";
  // A drag across the spectrogram selects that stretch of time, as in the ruler.
  const double t0 = speech_start + 0.1, t1 = speech_start + 0.4;
  QTest::mousePress(tracks, Qt::LeftButton, {}, QPoint(static_cast<int>(tracks->TimeToX(t0)), spectrogram));
  QTest::mouseMove(tracks, QPoint(static_cast<int>(tracks->TimeToX(t1)), spectrogram));
  QTest::mouseRelease(tracks, Qt::LeftButton, {}, QPoint(static_cast<int>(tracks->TimeToX(t1)), spectrogram));
  const auto& selection = window->context()->time_selection();
  const double pixel_s = tracks->XToTime(1) - tracks->XToTime(0);
  EXPECT_NEAR(selection.t0_s, t0, 1.5 * pixel_s);
  EXPECT_NEAR(selection.t1_s, t1, 1.5 * pixel_s);
  SaveWindowShot(*window, "acoustic_rows");
}

}  // namespace
}  // namespace facecap::test
