#pragma once
// Shared by the render suites: the shipped face loaded once, pixel boxes around feature points,
// and small .fap / WAV fixtures written by facecap's own writers.
#include <filesystem>
#include <map>
#include <string>

#include "core/fap_sequence.h"
#include "face/face_model.h"
#include "render/face_renderer.h"

namespace facecap::test {

const face::FaceModel& ShippedModel();
// The renderers need an X display; under ctest `./run.sh test` wraps the suite in xvfb-run.
// Fails the calling test with the command to use when there is none.
bool HaveDisplay();

// The picture position of feature point `id` ("2.4") on the neutral face.
Eigen::Vector2d FeaturePixel(const render::FaceRenderer& renderer, const std::string& id);
// A square box of half side `half` pixels around a picture position.
render::PixelBox BoxAround(const Eigen::Vector2d& centre, int half);

// A stream of `frames` frames at `fps` in which every frame sends `values` (FAP id → FAPU).
core::FapSequence ConstantFaps(std::int64_t frames, double fps, const std::map<int, double>& values);
// A mono sine of `seconds` at `rate_hz`, written as 16-bit WAV.
void WriteTone(const std::filesystem::path& path, double seconds, double rate_hz, double frequency_hz = 440.0);

}  // namespace facecap::test
