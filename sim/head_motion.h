#pragma once
// Smooth head motion of a speaking actor: slow sways in all six degrees of freedom, bounded to
// about ±15° and ±30 mm, plus small nods linked to stressed syllables. Poses are lab_from_head.
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace facecap::sim {

struct HeadMotionOptions {
  double max_rotation_deg = 15.0;     // bound on each of yaw, pitch, roll
  double max_translation_mm = 30.0;   // bound on each axis of the sway
  double nod_deg = 3.0;               // pitch-down amplitude of a stress-linked nod
  double nod_width_s = 0.15;          // Gaussian half-width of a nod
  // Where the head sits in the lab when the sway is zero (QTM-style lab: z up, actor facing +y).
  Eigen::Vector3d lab_position_mm = Eigen::Vector3d(0.0, 0.0, 1600.0);
  void Check() const;
};

struct HeadPose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // lab_from_head rotation
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();   // lab_from_head translation, mm
  Eigen::Vector3d Apply(const Eigen::Vector3d& point_in_head) const { return rotation * point_in_head + translation; }
};

// Yaw (about head y), pitch (about head x, positive = nose up) and roll (about head z), radians.
struct HeadAngles {
  double yaw = 0.0, pitch = 0.0, roll = 0.0;
};

// `frames` poses at `rate_hz`. `nod_times_s` are the stressed syllables (seconds from frame 0).
// Deterministic for a given generator state.
std::vector<HeadPose> GenerateHeadMotion(std::int64_t frames, double rate_hz, std::span<const double> nod_times_s,
                                         const HeadMotionOptions& options, std::mt19937_64& rng,
                                         std::vector<HeadAngles>* angles = nullptr);

// The rotation from the head frame (MPEG-4: +x face's left, +y up, +z forward) into the lab frame
// when the actor stands upright facing the lab's +y axis (towards the cameras) with z up.
Eigen::Matrix3d LabFromHeadUpright();

}  // namespace facecap::sim
