#include "bench/generated_take.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace facecap::bench {

core::Take GenerateTake(const GeneratedTakeSpec& spec) {
  const auto frames = static_cast<std::int64_t>(std::llround(spec.seconds * spec.rate_hz));
  std::vector<std::string> names;
  for (int m = 0; m < spec.markers; ++m) names.push_back("M" + std::to_string(m + 1));
  core::Take take(names, frames, spec.rate_hz);
  std::mt19937_64 rng(20261212);
  std::uniform_real_distribution<double> phase(0.0, 6.283185307179586);
  std::normal_distribution<float> noise(0.0f, 0.2f);
  std::vector<double> base(3 * spec.markers), ph(3 * spec.markers);
  for (int i = 0; i < 3 * spec.markers; ++i) {
    base[i] = 100.0 + 10.0 * i;
    ph[i] = phase(rng);
  }
  // Gaps: each marker gets one gap per 1/missing_fraction seconds-ish, 0.5 s long.
  const int gap_frames = static_cast<int>(0.5 * spec.rate_hz);
  const std::int64_t gap_period =
      spec.missing_fraction > 0 ? static_cast<std::int64_t>(gap_frames / spec.missing_fraction) : 0;
  for (std::int64_t f = 0; f < frames; ++f) {
    const double t = f / spec.rate_hz;
    float* row = take.positions.row(f).data();
    for (int m = 0; m < spec.markers; ++m) {
      const bool in_gap = gap_period > 0 && ((f + 997 * m) % gap_period) < gap_frames;
      if (in_gap) continue;  // stays missing
      for (int c = 0; c < 3; ++c) {
        const int i = 3 * m + c;
        row[i] = static_cast<float>(base[i] + 20.0 * std::sin(2.0 * t + ph[i])) + noise(rng);
      }
      take.residuals(f, m) = 0.5f + 0.25f * static_cast<float>((f + m) % 4);
      take.camera_masks(f, m) = static_cast<std::uint8_t>(0x7f & (m + 1));
      take.flags(f, m) = core::kMeasured;
    }
  }
  const auto analog_samples = static_cast<std::size_t>(std::llround(spec.seconds * spec.analog_rate_hz));
  for (int c = 0; c < spec.analog_channels; ++c) {
    core::AnalogChannel channel;
    channel.name = "Analog " + std::to_string(c + 1);
    channel.unit = "V";
    channel.rate_hz = spec.analog_rate_hz;
    channel.samples.resize(analog_samples);
    for (std::size_t s = 0; s < analog_samples; ++s)
      channel.samples[s] = static_cast<float>(std::sin(0.01 * s + c)) + 0.01f * noise(rng);
    take.analog.push_back(std::move(channel));
  }
  take.metadata["generator"] = "facecap bench";
  return take;
}

}  // namespace facecap::bench
