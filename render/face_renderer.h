#pragma once
// Draws the talking head offscreen into RGB images: the CLI's videos and contact sheets, tests,
// and anything else that wants pictures without a window. VTK stays behind this header (the
// studio, which hosts VTK views itself, uses FaceScene directly). Needs an X display — under
// a headless machine run through `xvfb-run -a -s "-screen 0 1280x800x24"` (Mesa renders there).
#include <memory>
#include <string>

#include <Eigen/Core>

#include "face/face_deformer.h"
#include "face/face_model.h"
#include "render/face_look.h"
#include "render/rgb_image.h"

namespace facecap::render {

struct RenderSettings {
  int width = 640;   // pixels; even sizes are what video encoders take
  int height = 480;
  View view = View::kFront;
  FaceLook look;
  // Anti-aliasing: FXAA (a cheap filter over the finished picture) and/or multisampling
  // (samples per pixel, 0 = none; sharper edges, but 3–4 times the drawing time under Mesa's
  // llvmpipe: bench_render).
  bool fxaa = true;
  int multisamples = 0;

  // Throws OptionsError naming the field: width and height 16..8192, multisamples 0..16, the look's rules.
  void Check() const;
};

// Throws Error saying how to get one when no X display can be opened ($DISPLAY unset or refused).
void RequireDisplay();

class FaceRenderer {
 public:
  // Rigs the model (FaceDeformer) and opens an offscreen render window of the settings' size.
  // Throws OptionsError for bad settings, Error when there is no display or the rig does not fit.
  explicit FaceRenderer(const face::FaceModel& model, const RenderSettings& settings = {});
  ~FaceRenderer();
  FaceRenderer(const FaceRenderer&) = delete;
  FaceRenderer& operator=(const FaceRenderer&) = delete;

  // The face for one frame of FAP values (FAPU; face::FapValues), drawn into `image` (resized).
  void Render(const face::FapValues& faps, RgbImage& image);
  // The face with these vertex positions (3 × vertex_count, mm, head frame).
  void RenderVertices(const Eigen::Matrix3Xf& vertices, RgbImage& image);

  void SetView(View view);
  // Text drawn over the picture's top-left and top-right corners (empty: none), e.g. the
  // contact sheet's row and column labels.
  void SetCaptions(const std::string& top_left, const std::string& top_right);

  // Where a head-frame point lands in the picture for the current view: pixel coordinates with
  // (0, 0) the top-left corner of the top-left pixel.
  Eigen::Vector2d PixelOf(const Eigen::Vector3d& point_mm) const;

  const face::FaceDeformer& deformer() const;
  const RenderSettings& settings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facecap::render
