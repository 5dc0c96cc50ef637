#include "sim/head_motion.h"

#include <cmath>

#include "core/options.h"

namespace facecap::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A band-limited random wave in [-1, 1]: three sinusoids between 0.05 and 0.5 Hz with random
// phases, normalised by the sum of their amplitudes so the bound holds exactly.
struct SlowWave {
  double frequency[3], phase[3], amplitude[3];
  explicit SlowWave(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> f(0.05, 0.5), p(0.0, 2 * kPi), a(0.3, 1.0);
    double total = 0;
    for (int k = 0; k < 3; ++k) {
      frequency[k] = f(rng);
      phase[k] = p(rng);
      amplitude[k] = a(rng);
      total += amplitude[k];
    }
    for (double& value : amplitude) value /= total;
  }
  double operator()(double t) const {
    double value = 0;
    for (int k = 0; k < 3; ++k) value += amplitude[k] * std::sin(2 * kPi * frequency[k] * t + phase[k]);
    return value;
  }
};

}  // namespace

void HeadMotionOptions::Check() const {
  CheckOption(max_rotation_deg >= 0 && max_rotation_deg <= 45, "head_motion", "max_rotation_deg", max_rotation_deg,
              "must be in [0, 45]");
  CheckOption(max_translation_mm >= 0 && max_translation_mm <= 200, "head_motion", "max_translation_mm",
              max_translation_mm, "must be in [0, 200]");
  CheckOption(nod_deg >= 0 && nod_deg <= 10, "head_motion", "nod_deg", nod_deg, "must be in [0, 10]");
  CheckOption(nod_width_s > 0, "head_motion", "nod_width_s", nod_width_s, "must be > 0");
}

Eigen::Matrix3d LabFromHeadUpright() {
  // Facing +y with z up, the actor's left is up × forward = z × y = −x. Columns are the head
  // axes expressed in the lab: x → −x, y (up) → +z, z (forward) → +y; determinant +1.
  Eigen::Matrix3d rotation;
  rotation.col(0) = Eigen::Vector3d(-1, 0, 0);
  rotation.col(1) = Eigen::Vector3d(0, 0, 1);
  rotation.col(2) = Eigen::Vector3d(0, 1, 0);
  return rotation;
}

std::vector<HeadPose> GenerateHeadMotion(std::int64_t frames, double rate_hz, std::span<const double> nod_times_s,
                                         const HeadMotionOptions& options, std::mt19937_64& rng,
                                         std::vector<HeadAngles>* angles) {
  options.Check();
  const SlowWave yaw_wave(rng), pitch_wave(rng), roll_wave(rng), x_wave(rng), y_wave(rng), z_wave(rng);
  const double max_rotation = options.max_rotation_deg * kPi / 180.0;
  const double nod = options.nod_deg * kPi / 180.0;
  // Nods eat into the pitch budget so the ±bound still holds with them.
  const double pitch_sway = std::max(0.0, max_rotation - nod);
  const Eigen::Matrix3d upright = LabFromHeadUpright();
  std::vector<HeadPose> poses(static_cast<std::size_t>(std::max<std::int64_t>(frames, 0)));
  if (angles) angles->assign(poses.size(), HeadAngles{});
  for (std::size_t f = 0; f < poses.size(); ++f) {
    const double t = static_cast<double>(f) / rate_hz;
    double nod_amount = 0;
    for (double centre : nod_times_s) {
      const double u = (t - centre) / options.nod_width_s;
      nod_amount = std::max(nod_amount, std::exp(-0.5 * u * u));
    }
    HeadAngles a;
    a.yaw = max_rotation * yaw_wave(t);
    a.pitch = pitch_sway * pitch_wave(t) - nod * nod_amount;
    a.roll = 0.5 * max_rotation * roll_wave(t);
    const Eigen::Matrix3d sway = (Eigen::AngleAxisd(a.yaw, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(a.pitch, -Eigen::Vector3d::UnitX()) *
                                  Eigen::AngleAxisd(a.roll, Eigen::Vector3d::UnitZ()))
                                     .toRotationMatrix();
    poses[f].rotation = upright * sway;
    poses[f].translation = options.lab_position_mm + options.max_translation_mm * Eigen::Vector3d(x_wave(t), y_wave(t), z_wave(t));
    if (angles) (*angles)[f] = a;
  }
  return poses;
}

}  // namespace facecap::sim
