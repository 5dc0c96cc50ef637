#include "apps/facecap/demo_data.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace facecap::cli {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRateHz = 60.0;
constexpr double kSeconds = 3.0;
constexpr double kAnalogRateHz = 600.0;  // 10 samples per frame
constexpr double kAudioRateHz = 16000.0;

struct DemoMarker {
  const char* name;
  double x, y, z;     // neutral position, mm, MPEG-4 head frame (+x face's left, +y up, +z forward)
  double jaw_weight;  // how much the marker follows the jaw opening
};

// A few of the paper's markers: the four references and some lip, jaw and brow points.
constexpr DemoMarker kMarkers[] = {
    {"LeftEar", 75, -5, -95, 0},        {"RightEar", -75, -5, -95, 0},
    {"ForeheadLeft", 30, 75, 5, 0},     {"ForeheadRight", -30, 75, 5, 0},
    {"UpperLip", 0, -38, 22, 0.15},     {"LowerLip", 0, -52, 20, 0.8},
    {"LipCornerLeft", 25, -45, 10, 0.4}, {"LipCornerRight", -25, -45, 10, 0.4},
    {"Chin", 0, -80, 12, 1.0},          {"BrowLeft", 35, 40, 12, 0},
    {"BrowRight", -35, 40, 12, 0},      {"NoseTip", 0, -5, 35, 0},
};

// Jaw opening in mm at time t: syllable-rate opening and closing while "speaking" 0.4 … 2.6 s.
double JawOpening(double t) {
  if (t < 0.4 || t > 2.6) return 0.0;
  return 6.0 * std::pow(std::sin(kPi * (t - 0.4) * 2.5), 2);
}

core::Take GenerateTake(std::mt19937_64& rng) {
  std::vector<std::string> names;
  for (const auto& marker : kMarkers) names.emplace_back(marker.name);
  const auto frames = static_cast<std::int64_t>(kSeconds * kRateHz);
  core::Take take(names, frames, kRateHz);
  take.first_frame = 1;
  take.metadata["description"] = "facecap demo take";
  std::normal_distribution<double> noise(0.0, 0.2);
  for (std::int64_t f = 0; f < frames; ++f) {
    const double t = f / kRateHz;
    // Head motion: a slow nod about x and a turn about y, plus a drift, on top of a lab offset.
    const double pitch = 0.12 * std::sin(2 * kPi * 0.4 * t), yaw = 0.2 * std::sin(2 * kPi * 0.25 * t);
    const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()))
                                         .toRotationMatrix();
    const Eigen::Vector3d translation(200.0 + 10 * t, 300.0, 1500.0);
    for (int m = 0; m < take.marker_count(); ++m) {
      const DemoMarker& marker = kMarkers[m];
      Eigen::Vector3d local(marker.x, marker.y - marker.jaw_weight * JawOpening(t), marker.z);
      if (std::string(marker.name).rfind("Brow", 0) == 0) local.y() += 2.0 * std::sin(2 * kPi * 1.5 * t);
      const Eigen::Vector3d lab = rotation * local + translation +
                                  Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      take.Position(f, m) = lab.cast<float>();
      take.residuals(f, m) = static_cast<float>(0.2 + 0.1 * std::abs(noise(rng)));
      take.camera_masks(f, m) = static_cast<std::uint8_t>(0x0f | ((m % 3) << 4));
      take.flags(f, m) = core::kMeasured;
    }
  }
  // Occlusion gaps where a real tracker loses lips and chin during wide openings.
  for (std::int64_t f = 70; f < 82; ++f) take.SetMissing(f, take.FindMarker("LowerLip"));
  for (std::int64_t f = 120; f < 126; ++f) take.SetMissing(f, take.FindMarker("Chin"));

  // Analog: the tracker's sync pulse train (one pulse per frame) and a slow "force" channel.
  const auto samples = static_cast<std::size_t>(kSeconds * kAnalogRateHz);
  core::AnalogChannel sync{"Sync", "V", "tracker frame pulse", kAnalogRateHz, {}, 1.0, 0.0};
  core::AnalogChannel breath{"Breath", "V", "breathing belt", kAnalogRateHz, {}, 1.0, 0.0};
  for (std::size_t s = 0; s < samples; ++s) {
    sync.samples.push_back(s % 10 < 2 ? 5.0f : 0.0f);
    breath.samples.push_back(static_cast<float>(std::sin(2 * kPi * 0.3 * s / kAnalogRateHz) + 0.01 * noise(rng)));
  }
  take.analog = {std::move(sync), std::move(breath)};
  take.events = {{"SentenceStart", 0.4, "General", "prompt shown"}, {"SentenceEnd", 2.6, "General", ""}};
  return take;
}

core::Annotation GenerateLabels() {
  // "hej då" /h E j d o:/ with silences, in espeak-style Swedish mnemonics.
  core::Annotation labels;
  labels.start_s = 0.0;
  labels.end_s = kSeconds;
  core::LabelTier words{"words", core::TierKind::kInterval, 0.0, kSeconds, {}, {}};
  words.intervals = {{0.0, 0.4, ""}, {0.4, 1.4, "hej"}, {1.4, 2.6, "då"}, {2.6, kSeconds, ""}};
  core::LabelTier phones{"phones", core::TierKind::kInterval, 0.0, kSeconds, {}, {}};
  phones.intervals = {{0.0, 0.4, "sil"}, {0.4, 0.7, "h"},  {0.7, 1.1, "E"},  {1.1, 1.4, "j"},
                      {1.4, 1.8, "d"},   {1.8, 2.6, "o:"}, {2.6, kSeconds, "sil"}};
  core::LabelTier stress{"stress", core::TierKind::kPoint, 0.0, kSeconds, {}, {}};
  stress.points = {{0.9, "'"}, {2.1, "'"}};
  labels.tiers = {std::move(words), std::move(phones), std::move(stress)};
  return labels;
}

core::AudioTrack GenerateAudio() {
  // Channel 0: a voiced buzz while speaking; channel 1: the sync pulse at the frame rate.
  const auto frames = static_cast<std::int64_t>(kSeconds * kAudioRateHz);
  core::AudioTrack audio(2, frames, kAudioRateHz);
  audio.channel_names = {"speech", "sync"};
  for (std::int64_t i = 0; i < frames; ++i) {
    const double t = i / kAudioRateHz;
    const double envelope = (t > 0.4 && t < 2.6) ? 0.3 : 0.0;
    audio.samples(i, 0) = static_cast<float>(envelope * (std::sin(2 * kPi * 140 * t) + 0.4 * std::sin(2 * kPi * 280 * t)));
    const double phase = std::fmod(t * kRateHz, 1.0);
    audio.samples(i, 1) = phase < 0.2 ? 0.8f : -0.8f;
  }
  return audio;
}

core::FapSequence GenerateFaps(const core::Take& take) {
  core::FapSequence faps(take.frame_count(), take.rate_hz);
  faps.name = "demo";
  faps.comments = {"facecap demo: open_jaw (3), lower_t_midlip (5) and raise_l/r_i_eyebrow (31, 32)"};
  for (std::int64_t f = 0; f < take.frame_count(); ++f) {
    const double t = f / take.rate_hz;
    faps.Set(f, 3, std::round(JawOpening(t) * 100));  // mouth-nose separation units ≈ 0.03 mm … rounded
    faps.Set(f, 5, std::round(JawOpening(t) * 60));
    faps.Set(f, 31, std::round(40 * std::sin(2 * kPi * 1.5 * t)));
    faps.Set(f, 32, std::round(40 * std::sin(2 * kPi * 1.5 * t)));
  }
  return faps;
}

}  // namespace

DemoRecording GenerateDemoRecording() {
  std::mt19937_64 rng(20261212);
  DemoRecording recording;
  recording.take = GenerateTake(rng);
  recording.labels = GenerateLabels();
  recording.audio = GenerateAudio();
  recording.faps = GenerateFaps(recording.take);
  return recording;
}

}  // namespace facecap::cli
