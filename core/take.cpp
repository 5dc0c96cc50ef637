#include "core/take.h"

#include <cmath>
#include <limits>
#include <utility>

#include "core/memory.h"

namespace facecap::core {

Take::Take(std::vector<std::string> names, std::int64_t frames, double rate)
    : rate_hz(rate), marker_names(std::move(names)) {
  ResizeFrames(frames);
}

void Take::ResizeFrames(std::int64_t frames) {
  const std::int64_t old_frames = positions.rows();
  const int markers = marker_count();
  positions.conservativeResize(frames, 3 * markers);
  residuals.conservativeResize(frames, markers);
  camera_masks.conservativeResize(frames, markers);
  flags.conservativeResize(frames, markers);
  if (frames > old_frames) {
    if (old_frames == 0) {  // fresh storage, about to be filled
      AdviseHugePagesFor(positions);
      AdviseHugePagesFor(residuals);
    }
    const std::int64_t added = frames - old_frames;
    positions.bottomRows(added).setConstant(std::numeric_limits<float>::quiet_NaN());
    residuals.bottomRows(added).setConstant(-1.0f);
    camera_masks.bottomRows(added).setZero();
    flags.bottomRows(added).setZero();
  }
}

int Take::FindMarker(const std::string& name) const {
  for (int i = 0; i < marker_count(); ++i)
    if (marker_names[i] == name) return i;
  return -1;
}

bool Take::IsPresent(std::int64_t frame, int marker) const {
  return !std::isnan(positions(frame, 3 * marker));
}

void Take::ExchangeSamples(std::int64_t frame, int a, int b) {
  const Eigen::Vector3f at_a = Position(frame, a);
  Position(frame, a) = Position(frame, b);
  Position(frame, b) = at_a;
  std::swap(residuals(frame, a), residuals(frame, b));
  std::swap(camera_masks(frame, a), camera_masks(frame, b));
  std::swap(flags(frame, a), flags(frame, b));
}

void Take::SetMissing(std::int64_t frame, int marker) {
  Position(frame, marker).setConstant(std::numeric_limits<float>::quiet_NaN());
  residuals(frame, marker) = -1.0f;
  camera_masks(frame, marker) = 0;
  flags(frame, marker) = 0;
}

double Take::PresentFraction() const {
  const std::int64_t total = frame_count() * marker_count();
  if (total == 0) return 0.0;
  std::int64_t present = 0;
  for (std::int64_t f = 0; f < frame_count(); ++f)
    for (int m = 0; m < marker_count(); ++m) present += IsPresent(f, m) ? 1 : 0;
  return static_cast<double>(present) / static_cast<double>(total);
}

bool SamePositions(const Take& a, const Take& b) {
  if (a.frame_count() != b.frame_count() || a.marker_names != b.marker_names) return false;
  for (Eigen::Index i = 0; i < a.positions.size(); ++i) {
    const float x = a.positions.data()[i], y = b.positions.data()[i];
    if (!(x == y || (std::isnan(x) && std::isnan(y)))) return false;
  }
  return true;
}

}  // namespace facecap::core
