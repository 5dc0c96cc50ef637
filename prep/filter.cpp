#include "prep/filter.h"

#include <cmath>
#include <numbers>
#include <string>

#include "core/error.h"
#include "core/options.h"

namespace facecap::prep {

void FilterOptions::Check(double rate_hz) const {
  CheckOption(order >= 1 && order <= 8, "filter", "order", order, "must be in 1..8");
  CheckOption(std::isfinite(cutoff_hz) && cutoff_hz > 0, "filter", "cutoff_hz", cutoff_hz, "must be > 0");
  if (rate_hz > 0)
    CheckOption(cutoff_hz < rate_hz / 2, "filter", "cutoff_hz", cutoff_hz,
                "must be < Nyquist (" + DescribeValue(rate_hz / 2) + " Hz at " + DescribeValue(rate_hz) + " Hz)");
}

std::vector<Biquad> DesignButterworthLowPass(int order, double cutoff_hz, double rate_hz) {
  FACECAP_CHECK(order >= 1 && order <= 8);
  FACECAP_CHECK(rate_hz > 0 && cutoff_hz > 0 && cutoff_hz < rate_hz / 2);
  using std::numbers::pi;
  // Pre-warp so the bilinear transform's frequency compression puts −3 dB exactly at cutoff_hz.
  const double fs2 = 2 * rate_hz;
  const double omega = fs2 * std::tan(pi * cutoff_hz / rate_hz);
  const auto to_z = [&](std::complex<double> s) { return (fs2 + s) / (fs2 - s); };
  std::vector<Biquad> sections;
  // Analog prototype poles exp(iπ(2k + n − 1) / 2n), k = 1..n, in conjugate pairs (k, n + 1 − k).
  for (int k = 1; k <= order / 2; ++k) {
    const std::complex<double> pole = omega * std::polar(1.0, pi * (2.0 * k + order - 1) / (2.0 * order));
    const std::complex<double> z = to_z(pole);
    Biquad q;
    q.a1 = -2 * z.real();
    q.a2 = std::norm(z);
    // Both zeros at z = −1; scale each section to unit DC gain so the cascade has it too and no
    // section's gain grows large (keeps high orders at low cutoffs accurate).
    const double g = (1 + q.a1 + q.a2) / 4.0;
    q.b0 = g;
    q.b1 = 2 * g;
    q.b2 = g;
    sections.push_back(q);
  }
  if (order % 2 == 1) {
    const double z = to_z(std::complex<double>(-omega, 0)).real();
    Biquad q;
    q.a1 = -z;
    const double g = (1 + q.a1) / 2.0;
    q.b0 = g;
    q.b1 = g;
    sections.push_back(q);
  }
  return sections;
}

std::complex<double> FrequencyResponse(std::span<const Biquad> sections, double f_hz, double rate_hz) {
  const std::complex<double> zi = std::polar(1.0, -2 * std::numbers::pi * f_hz / rate_hz);  // z⁻¹
  std::complex<double> h = 1.0;
  for (const Biquad& q : sections)
    h *= (q.b0 + q.b1 * zi + q.b2 * zi * zi) / (1.0 + q.a1 * zi + q.a2 * zi * zi);
  return h;
}

void SosFilter(std::span<const Biquad> sections, std::span<double> x, std::span<double> state) {
  FACECAP_CHECK(state.size() == 2 * sections.size());
  for (double& sample : x) {
    double v = sample;
    for (std::size_t s = 0; s < sections.size(); ++s) {
      const Biquad& q = sections[s];
      double& z0 = state[2 * s];
      double& z1 = state[2 * s + 1];
      const double y = q.b0 * v + z0;
      z0 = q.b1 * v - q.a1 * y + z1;
      z1 = q.b2 * v - q.a2 * y;
      v = y;
    }
    sample = v;
  }
}

int FiltFiltPadLength(std::span<const Biquad> sections) {
  int zero_b2 = 0, zero_a2 = 0;
  for (const Biquad& q : sections) {
    zero_b2 += q.b2 == 0 ? 1 : 0;
    zero_a2 += q.a2 == 0 ? 1 : 0;
  }
  return 3 * (2 * static_cast<int>(sections.size()) + 1 - std::min(zero_b2, zero_a2));
}

namespace {

// Steady-state states of the cascade for a unit step (SciPy sosfilt_zi): each section's DF2T
// state at constant input, scaled by the DC gain of the sections before it.
std::vector<double> StepStates(std::span<const Biquad> sections) {
  std::vector<double> zi(2 * sections.size());
  double scale = 1.0;
  for (std::size_t s = 0; s < sections.size(); ++s) {
    const Biquad& q = sections[s];
    const double gain = (q.b0 + q.b1 + q.b2) / (1 + q.a1 + q.a2);
    const double z1 = q.b2 - q.a2 * gain;
    const double z0 = q.b1 - q.a1 * gain + z1;
    zi[2 * s] = scale * z0;
    zi[2 * s + 1] = scale * z1;
    scale *= gain;
  }
  return zi;
}

}  // namespace

std::vector<double> FiltFilt(std::span<const Biquad> sections, std::span<const double> x) {
  const std::size_t pad = static_cast<std::size_t>(FiltFiltPadLength(sections));
  const std::size_t n = x.size();
  FACECAP_CHECK(n > pad);
  // Odd extension about the end samples: continues value and slope, so the start-up transient of
  // each pass happens in the padding rather than in the data.
  std::vector<double> ext(n + 2 * pad);
  for (std::size_t i = 0; i < pad; ++i) {
    ext[i] = 2 * x[0] - x[pad - i];
    ext[pad + n + i] = 2 * x[n - 1] - x[n - 2 - i];
  }
  std::copy(x.begin(), x.end(), ext.begin() + static_cast<std::ptrdiff_t>(pad));
  const std::vector<double> zi = StepStates(sections);
  std::vector<double> state(zi.size());
  for (std::size_t i = 0; i < zi.size(); ++i) state[i] = zi[i] * ext.front();
  SosFilter(sections, ext, state);
  std::reverse(ext.begin(), ext.end());
  for (std::size_t i = 0; i < zi.size(); ++i) state[i] = zi[i] * ext.front();
  SosFilter(sections, ext, state);
  std::reverse(ext.begin(), ext.end());
  return {ext.begin() + static_cast<std::ptrdiff_t>(pad), ext.begin() + static_cast<std::ptrdiff_t>(pad + n)};
}

FilterSummary RunFilter(PrepTake& take, const SessionContext& context, const FilterOptions& options) {
  (void)context;
  options.Check();
  FilterSummary summary;
  summary.head_frame = take.head.has_value();
  core::Take& work = take.head ? *take.head : take.lab;
  const std::string where = "take " + take.id + ", filter: ";
  if (!(work.rate_hz > 0)) throw Error(where + "the take has no frame rate; set rate_hz before filtering");
  options.Check(work.rate_hz);
  if (take.head && (take.head->frame_count() != take.lab.frame_count() ||
                    take.head->marker_count() != take.lab.marker_count()))
    throw Error(where + "the head-frame markers do not match the lab markers in shape; rerun the head frame stage");

  const std::vector<Biquad> sections = DesignButterworthLowPass(options.order, options.cutoff_hz, work.rate_hz);
  const std::int64_t pad = FiltFiltPadLength(sections);
  const std::int64_t frames = work.frame_count();
  const auto usable = [&](std::int64_t f, int m) {
    return work.IsPresent(f, m) && !(work.flags(f, m) & core::kInvalid);
  };
  const bool pose_rows = take.head && take.head_pose.rows() == frames && take.head_pose.cols() == 12;
  std::vector<double> run;
  double change2 = 0;
  for (int m = 0; m < work.marker_count(); ++m) {
    for (std::int64_t f = 0; f < frames;) {
      if (!usable(f, m)) {
        ++f;
        continue;
      }
      const std::int64_t first = f;
      while (f < frames && usable(f, m)) ++f;
      const std::int64_t length = f - first;
      if (length <= pad) {
        ++summary.runs_too_short;
        summary.samples_unfiltered += length;
        continue;
      }
      ++summary.runs_filtered;
      summary.samples_filtered += length;
      run.resize(static_cast<std::size_t>(length));
      for (int c = 0; c < 3; ++c) {
        for (std::int64_t i = 0; i < length; ++i) run[static_cast<std::size_t>(i)] = work.positions(first + i, 3 * m + c);
        const std::vector<double> out = FiltFilt(sections, run);
        for (std::int64_t i = 0; i < length; ++i) {
          const double delta = out[static_cast<std::size_t>(i)] - run[static_cast<std::size_t>(i)];
          change2 += delta * delta;
          work.positions(first + i, 3 * m + c) = static_cast<float>(out[static_cast<std::size_t>(i)]);
        }
      }
      if (!pose_rows) continue;
      // Keep the lab frame consistent with the filtered head frame where the pose says how.
      for (std::int64_t g = first; g < f; ++g) {
        const auto pose = take.head_pose.row(g);
        if (!pose.allFinite() || !take.lab.IsPresent(g, m) || (take.lab.flags(g, m) & core::kInvalid)) continue;
        Eigen::Matrix3d r;
        r << pose(0), pose(1), pose(2), pose(3), pose(4), pose(5), pose(6), pose(7), pose(8);
        const Eigen::Vector3d head = work.Position(g, m).cast<double>();
        take.lab.Position(g, m) = (r * head + Eigen::Vector3d(pose(9), pose(10), pose(11))).cast<float>();
        ++summary.lab_samples_updated;
      }
    }
  }
  summary.rms_change_mm =
      summary.samples_filtered > 0 ? std::sqrt(change2 / static_cast<double>(summary.samples_filtered)) : 0.0;
  take.AddHistory(core::Stage::kFilter, {{"frame", summary.head_frame ? "head" : "lab"},
                             {"order", options.order},
                             {"cutoff_hz", options.cutoff_hz},
                             {"zero_phase", true},
                             {"runs_filtered", summary.runs_filtered},
                             {"runs_too_short", summary.runs_too_short},
                             {"samples_filtered", summary.samples_filtered},
                             {"samples_unfiltered", summary.samples_unfiltered},
                             {"lab_samples_updated", summary.lab_samples_updated},
                             {"rms_change_mm", summary.rms_change_mm}});
  return summary;
}

}  // namespace facecap::prep
