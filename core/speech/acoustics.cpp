#include "core/speech/acoustics.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <numbers>

#include "core/options.h"
#include "core/parallel.h"

namespace facecap::core {
namespace {

constexpr double kPcmScale = 1.0 / 32768.0;           // Praat's reading of 16-bit samples, Pa
constexpr double kReferencePressureSquared = 4e-10;   // (2·10⁻⁵ Pa)²
constexpr float kUndefined = std::numeric_limits<float>::quiet_NaN();

// Iterative radix-2 FFT of a fixed power-of-two size, twiddles computed once.
class Fft {
 public:
  explicit Fft(int size) : size_(size), twiddles_(size / 2) {
    for (int k = 0; k < size / 2; ++k) twiddles_[k] = std::polar(1.0, -2.0 * std::numbers::pi * k / size);
  }
  void Forward(std::vector<std::complex<double>>& data) const {
    for (int i = 1, j = 0; i < size_; ++i) {  // bit-reversal permutation
      int bit = size_ >> 1;
      for (; j & bit; bit >>= 1) j ^= bit;
      j ^= bit;
      if (i < j) std::swap(data[i], data[j]);
    }
    for (int length = 2; length <= size_; length <<= 1) {
      const int step = size_ / length;
      for (int start = 0; start < size_; start += length)
        for (int k = 0; k < length / 2; ++k) {
          const std::complex<double> odd = data[start + k + length / 2] * twiddles_[k * step];
          data[start + k + length / 2] = data[start + k] - odd;
          data[start + k] += odd;
        }
    }
  }

 private:
  int size_;
  std::vector<std::complex<double>> twiddles_;
};

int PowerOfTwoAtLeast(double n) {
  int size = 1;
  while (size < n && size < (1 << 22)) size <<= 1;
  return size;
}

// Praat's Gaussian window over u ∈ [0, 1]: e^{−12} at the ends is subtracted, so it falls to 0
// there without a step (a step would leak a tone's power 40 dB down across the whole spectrum).
double GaussianWindow(double u) {
  const double edge = std::exp(-12.0);
  return (std::exp(-48.0 * (u - 0.5) * (u - 0.5)) - edge) / (1.0 - edge);
}

// Modified Bessel function of the first kind, order 0 (power series; converges for all x).
double BesselI0(double x) {
  double sum = 1.0, term = 1.0;
  const double quarter_x2 = 0.25 * x * x;
  for (int k = 1; k < 500 && term > 1e-17 * sum; ++k) {
    term *= quarter_x2 / (static_cast<double>(k) * k);
    sum += term;
  }
  return sum;
}

// Runs job(first, end) over chunks of the requested times on the worker pool; each chunk keeps
// its own scratch.
void ForChunksOfTimes(std::size_t count, const std::function<void(std::int64_t, std::int64_t)>& job) {
  constexpr std::size_t kChunk = 32;
  ParallelFor((count + kChunk - 1) / kChunk, HardwareThreads(), [&](std::size_t chunk) {
    const std::size_t first = chunk * kChunk;
    job(static_cast<std::int64_t>(first), static_cast<std::int64_t>(std::min(count, first + kChunk)));
  });
}

void CheckRate(double rate_hz) {
  CheckOption(std::isfinite(rate_hz) && rate_hz > 0, "acoustics", "rate_hz", rate_hz, "must be > 0");
}

}  // namespace

void SpectrogramOptions::Check() const {
  CheckOption(std::isfinite(window_length_s) && window_length_s > 0 && window_length_s <= 1, "spectrogram",
              "window_length_s", window_length_s, "must be in (0, 1]");
  CheckOption(std::isfinite(max_frequency_hz) && max_frequency_hz > 0, "spectrogram", "max_frequency_hz",
              max_frequency_hz, "must be > 0");
  CheckOption(std::isfinite(max_bin_hz) && max_bin_hz > 0, "spectrogram", "max_bin_hz", max_bin_hz, "must be > 0");
}

void IntensityOptions::Check() const {
  CheckOption(std::isfinite(pitch_floor_hz) && pitch_floor_hz >= 1 && pitch_floor_hz <= 10000, "intensity",
              "pitch_floor_hz", pitch_floor_hz, "must be in [1, 10000]");
}

Spectra SpectraAt(std::span<const std::int16_t> pcm, double rate_hz, double start_s, std::span<const double> times_s,
                  const SpectrogramOptions& options) {
  options.Check();
  CheckRate(rate_hz);
  const auto window_samples = static_cast<std::int64_t>(std::llround(2.0 * options.window_length_s * rate_hz));
  const std::int64_t span = std::max<std::int64_t>(window_samples, 2);
  const int size = PowerOfTwoAtLeast(std::max<double>(static_cast<double>(span), rate_hz / options.max_bin_hz));
  Spectra out;
  out.bin_hz = rate_hz / size;
  out.bins = std::min(size / 2 + 1, static_cast<int>(std::floor(options.max_frequency_hz / out.bin_hz)) + 1);
  out.db.assign(times_s.size() * static_cast<std::size_t>(out.bins), kUndefined);
  std::vector<double> window(static_cast<std::size_t>(span));
  double window_power = 0.0;
  for (std::int64_t i = 0; i < span; ++i) {
    window[i] = GaussianWindow((i + 0.5) / static_cast<double>(span));
    window_power += window[i] * window[i];
  }
  // One-sided power spectral density in Pa²/Hz: 2|X|² / (Σw² · rate) (DC and Nyquist once).
  const double density = kPcmScale * kPcmScale / (window_power * rate_hz);
  const double sound_end_s = start_s + static_cast<double>(pcm.size()) / rate_hz;
  const Fft fft(size);
  ForChunksOfTimes(times_s.size(), [&](std::int64_t first, std::int64_t end) {
    std::vector<std::complex<double>> data(static_cast<std::size_t>(size));
    for (std::int64_t t = first; t < end; ++t) {
      const double time = times_s[t];
      if (!std::isfinite(time) || time < start_s || time > sound_end_s) continue;
      // Samples outside the sound count as silence: the display stays defined up to its edges.
      const std::int64_t left = std::llround((time - start_s) * rate_hz) - span / 2;
      std::fill(data.begin(), data.end(), std::complex<double>());
      for (std::int64_t i = 0; i < span; ++i) {
        const std::int64_t s = left + i;
        if (s >= 0 && s < static_cast<std::int64_t>(pcm.size())) data[i] = window[i] * pcm[s];
      }
      fft.Forward(data);
      float* row = out.db.data() + t * out.bins;
      for (int k = 0; k < out.bins; ++k) {
        const double one_sided = (k == 0 || 2 * k == size) ? 1.0 : 2.0;
        const double psd = one_sided * std::norm(data[k]) * density;
        row[k] = static_cast<float>(10.0 * std::log10(std::max(psd, 1e-30) / kReferencePressureSquared));
      }
    }
  });
  return out;
}

std::vector<float> IntensityAt(std::span<const std::int16_t> pcm, double rate_hz, double start_s,
                               std::span<const double> times_s, const IntensityOptions& options) {
  options.Check();
  CheckRate(rate_hz);
  // Kaiser β = 2π² + 0.5 ≈ 20.24 over twice the effective duration 3.2 / pitch floor (Praat).
  const double half_window_s = 3.2 / options.pitch_floor_hz;
  const auto half = static_cast<std::int64_t>(std::floor(half_window_s * rate_hz));
  const double beta = 2.0 * std::numbers::pi * std::numbers::pi + 0.5;
  std::vector<double> window(static_cast<std::size_t>(2 * half + 1));
  for (std::int64_t i = -half; i <= half; ++i) {
    const double x = static_cast<double>(i) / (half_window_s * rate_hz);
    const double root = 1.0 - x * x;
    window[i + half] = root <= 0 ? 0.0 : BesselI0(beta * std::sqrt(root));
  }
  std::vector<float> out(times_s.size(), kUndefined);
  const auto count = static_cast<std::int64_t>(pcm.size());
  ForChunksOfTimes(times_s.size(), [&](std::int64_t first, std::int64_t end) {
    for (std::int64_t t = first; t < end; ++t) {
      const double time = times_s[t];
      if (!std::isfinite(time)) continue;
      const std::int64_t centre = std::llround((time - start_s) * rate_hz);
      if (centre - half < 0 || centre + half >= count) continue;  // Praat: undefined at the edges
      double sum_w = 0.0, sum_wx = 0.0, sum_wx2 = 0.0;
      for (std::int64_t i = -half; i <= half; ++i) {
        const double w = window[i + half], x = pcm[centre + i] * kPcmScale;
        sum_w += w;
        sum_wx += w * x;
        sum_wx2 += w * x * x;
      }
      const double mean = options.subtract_mean ? sum_wx / sum_w : 0.0;
      const double power = std::max(sum_wx2 / sum_w - mean * mean, 1e-30);
      out[t] = static_cast<float>(10.0 * std::log10(power / kReferencePressureSquared));
    }
  });
  return out;
}

}  // namespace facecap::core
