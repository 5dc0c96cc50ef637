#include "sim/sync_signal.h"

#include <ltc.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "core/error.h"
#include "core/options.h"

namespace facecap::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Adds `value` over [begin, end) seconds with fractional coverage of the boundary samples.
void AddBox(double begin_s, double end_s, double rate_hz, float value, std::vector<float>& channel) {
  const double begin = begin_s * rate_hz, end = end_s * rate_hz;
  const auto first = static_cast<std::int64_t>(std::floor(begin));
  const auto last = static_cast<std::int64_t>(std::ceil(end));
  for (std::int64_t i = std::max<std::int64_t>(first, 0); i < last && i < static_cast<std::int64_t>(channel.size()); ++i) {
    const double covered = std::min<double>(i + 1, end) - std::max<double>(i, begin);
    if (covered > 0) channel[static_cast<std::size_t>(i)] += static_cast<float>(value * covered);
  }
}

struct LtcEncoderDeleter {
  void operator()(LTCEncoder* encoder) const { ltc_encoder_free(encoder); }
};

}  // namespace

std::string SmpteTimecode::ToString() const {
  char text[16];
  std::snprintf(text, sizeof text, "%02d:%02d:%02d:%02d", hours, minutes, seconds, frames);
  return text;
}

SmpteTimecode SmpteTimecode::Plus(std::int64_t count, int fps) const {
  const std::int64_t day = 24LL * 3600 * fps;
  std::int64_t total = ((hours * 60LL + minutes) * 60 + seconds) * fps + frames + count;
  total = ((total % day) + day) % day;
  SmpteTimecode result;
  result.frames = static_cast<int>(total % fps);
  total /= fps;
  result.seconds = static_cast<int>(total % 60);
  total /= 60;
  result.minutes = static_cast<int>(total % 60);
  result.hours = static_cast<int>(total / 60);
  return result;
}

void SyncSignalOptions::Check() const {
  CheckOption(amplitude > 0 && amplitude <= 1, "sync", "amplitude", amplitude, "must be in (0, 1]");
  CheckOption(pulse_width_fraction > 0 && pulse_width_fraction < 1, "sync", "pulse_width_fraction",
              pulse_width_fraction, "must be in (0, 1)");
  CheckOption(lowpass_hz > 0, "sync", "lowpass_hz", lowpass_hz, "must be > 0");
  CheckOption(highpass_hz >= 0, "sync", "highpass_hz", highpass_hz, "must be >= 0");
  CheckOption(noise_rms >= 0, "sync", "noise_rms", noise_rms, "must be >= 0");
  CheckOption(ltc_fps == 24 || ltc_fps == 25 || ltc_fps == 30, "sync", "ltc_fps", ltc_fps, "must be 24, 25 or 30");
}

void AddFramePulses(std::span<const double> frame_times_s, double frame_period_s, double rate_hz,
                    const SyncSignalOptions& options, std::vector<float>& channel) {
  const float value = static_cast<float>(options.inverted ? -options.amplitude : options.amplitude);
  const double width = options.pulse_width_fraction * frame_period_s;
  for (double t : frame_times_s) AddBox(t, t + width, rate_hz, value, channel);
}

void AddLtc(double start_s, double duration_s, const SmpteTimecode& start, double rate_hz, double drift_ppm,
            const SyncSignalOptions& options, std::vector<float>& channel) {
  const LTC_TV_STANDARD standard = options.ltc_fps == 25 ? LTC_TV_625_50
                                   : options.ltc_fps == 24 ? LTC_TV_FILM_24
                                                           : LTC_TV_525_60;
  std::unique_ptr<LTCEncoder, LtcEncoderDeleter> encoder(ltc_encoder_create(rate_hz * (1.0 + 1e-6 * drift_ppm), options.ltc_fps, standard, 0));
  if (!encoder) throw Error("libltc cannot encode " + std::to_string(options.ltc_fps) + " fps at " +
                            std::to_string(rate_hz) + " Hz");
  SMPTETimecode timecode{};
  std::snprintf(timecode.timezone, sizeof timecode.timezone, "+0000");
  timecode.years = 26;
  timecode.months = 12;
  timecode.days = 12;
  timecode.hours = static_cast<unsigned char>(start.hours);
  timecode.mins = static_cast<unsigned char>(start.minutes);
  timecode.secs = static_cast<unsigned char>(start.seconds);
  timecode.frame = static_cast<unsigned char>(start.frames);
  ltc_encoder_set_timecode(encoder.get(), &timecode);
  std::vector<ltcsnd_sample_t> buffer(ltc_encoder_get_buffersize(encoder.get()));
  const auto frames = static_cast<std::int64_t>(std::ceil(duration_s * options.ltc_fps));
  auto position = static_cast<std::int64_t>(std::llround(start_s * rate_hz));
  const float scale = static_cast<float>(options.amplitude / 127.0);
  for (std::int64_t f = 0; f < frames; ++f) {
    ltc_encoder_encode_frame(encoder.get());
    const int count = ltc_encoder_copy_buffer(encoder.get(), buffer.data());
    for (int i = 0; i < count; ++i, ++position)
      if (position >= 0 && position < static_cast<std::int64_t>(channel.size()))
        channel[static_cast<std::size_t>(position)] += scale * (static_cast<float>(buffer[static_cast<std::size_t>(i)]) - 128.0f);
    ltc_encoder_inc_timecode(encoder.get());
  }
}

void ApplyRecorderChain(double rate_hz, const SyncSignalOptions& options, std::mt19937_64& rng,
                        std::vector<float>& channel) {
  const double low = 1.0 - std::exp(-2 * kPi * options.lowpass_hz / rate_hz);
  const double high = std::exp(-2 * kPi * options.highpass_hz / rate_hz);
  double low_state = 0, previous_in = 0, high_state = 0;
  std::normal_distribution<double> noise(0.0, options.noise_rms);
  for (float& sample : channel) {
    low_state += low * (sample - low_state);
    high_state = high * (high_state + low_state - previous_in);
    previous_in = low_state;
    sample = static_cast<float>(high_state + (options.noise_rms > 0 ? noise(rng) : 0.0));
  }
}

}  // namespace facecap::sim
