#include "render/face_renderer.h"

#include <X11/Xlib.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

#include <vtkCamera.h>
#include <vtkNew.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include "core/error.h"
#include "core/options.h"
#include "render/face_scene.h"

namespace facecap::render {

void RenderSettings::Check() const {
  CheckOption(width >= 16 && width <= 8192, "RenderSettings", "width", width, "must be 16..8192 pixels");
  CheckOption(height >= 16 && height <= 8192, "RenderSettings", "height", height, "must be 16..8192 pixels");
  CheckOption(multisamples >= 0 && multisamples <= 16, "RenderSettings", "multisamples", multisamples, "must be 0..16");
  look.Check();
}

namespace {

const char* const kHowToGetADisplay =
    "; rendering needs an X display: on a machine without one run the command under "
    "xvfb-run -a -s \"-screen 0 1280x800x24\" (Mesa renders there)";

// Opens $DISPLAY. An X server resets itself when its last client leaves (Xvfb does by default),
// and a connection asked for during the reset is refused, so a refusal is retried for a while.
Display* OpenDisplay() {
  const char* name = std::getenv("DISPLAY");
  if (name == nullptr || *name == '\0') throw Error(std::string("DISPLAY is not set") + kHowToGetADisplay);
  for (int attempt = 0; attempt < 40; ++attempt) {
    if (Display* display = XOpenDisplay(name)) return display;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  throw Error(std::string("cannot open the X display \"") + name + "\"" + kHowToGetADisplay);
}

// The renderer's own connection, handed to VTK (whose X window aborts the process when it cannot
// open a display itself) and closed after the window is gone.
struct DisplayConnection {
  Display* display = OpenDisplay();
  DisplayConnection() = default;
  DisplayConnection(const DisplayConnection&) = delete;
  DisplayConnection& operator=(const DisplayConnection&) = delete;
  ~DisplayConnection() { XCloseDisplay(display); }
};

}  // namespace

void RequireDisplay() { DisplayConnection check; }

namespace {

vtkSmartPointer<vtkTextActor> MakeCaption(int font_size, bool right) {
  auto actor = vtkSmartPointer<vtkTextActor>::New();
  vtkTextProperty* text = actor->GetTextProperty();
  text->SetFontSize(font_size);
  text->SetColor(0.1, 0.1, 0.12);
  text->SetBold(true);
  text->SetJustification(right ? VTK_TEXT_RIGHT : VTK_TEXT_LEFT);
  text->SetVerticalJustification(VTK_TEXT_TOP);
  actor->SetVisibility(false);
  return actor;
}

}  // namespace

struct FaceRenderer::Impl {
  Impl(const face::FaceModel& model, const RenderSettings& s)
      : settings(s), deformer(model.mesh, model.rig), scene(model.mesh, model.rig, s.look) {}

  DisplayConnection connection;  // first: outlives the window
  RenderSettings settings;
  face::FaceDeformer deformer;
  FaceScene scene;
  Eigen::Matrix3Xf vertices;
  vtkSmartPointer<vtkRenderWindow> window;
  vtkSmartPointer<vtkRenderer> renderer;
  vtkSmartPointer<vtkTextActor> left_caption, right_caption;
  vtkSmartPointer<vtkUnsignedCharArray> readback;
};

FaceRenderer::FaceRenderer(const face::FaceModel& model, const RenderSettings& settings) {
  settings.Check();
  impl_ = std::make_unique<Impl>(model, settings);
  Impl& m = *impl_;
  m.renderer = vtkSmartPointer<vtkRenderer>::New();
  m.scene.AddTo(m.renderer);
  m.renderer->SetUseFXAA(settings.fxaa);
  m.window = vtkSmartPointer<vtkRenderWindow>::New();
  m.window->SetDisplayId(m.connection.display);
  m.window->SetOffScreenRendering(1);
  m.window->SetMultiSamples(settings.multisamples);
  m.window->SetSize(settings.width, settings.height);
  m.window->AddRenderer(m.renderer);
  const int font_size = std::max(10, settings.height / 18);
  const int pad = std::max(4, settings.height / 60);
  m.left_caption = MakeCaption(font_size, false);
  m.left_caption->SetDisplayPosition(pad, settings.height - pad);
  m.right_caption = MakeCaption(font_size, true);
  m.right_caption->SetDisplayPosition(settings.width - pad, settings.height - pad);
  m.renderer->AddActor2D(m.left_caption);
  m.renderer->AddActor2D(m.right_caption);
  m.readback = vtkSmartPointer<vtkUnsignedCharArray>::New();
  SetView(settings.view);
}

FaceRenderer::~FaceRenderer() = default;

void FaceRenderer::SetView(View view) {
  impl_->settings.view = view;
  impl_->scene.SetUpCamera(impl_->renderer->GetActiveCamera(), view,
                           static_cast<double>(impl_->settings.width) / impl_->settings.height);
}

void FaceRenderer::SetCaptions(const std::string& top_left, const std::string& top_right) {
  impl_->left_caption->SetInput(top_left.c_str());
  impl_->left_caption->SetVisibility(!top_left.empty());
  impl_->right_caption->SetInput(top_right.c_str());
  impl_->right_caption->SetVisibility(!top_right.empty());
}

void FaceRenderer::Render(const face::FapValues& faps, RgbImage& image) {
  impl_->deformer.Deform(faps, impl_->vertices);
  RenderVertices(impl_->vertices, image);
}

void FaceRenderer::RenderVertices(const Eigen::Matrix3Xf& vertices, RgbImage& image) {
  Impl& m = *impl_;
  m.scene.SetVertices(vertices);
  m.window->Render();
  const int w = m.settings.width, h = m.settings.height;
  // The offscreen window's picture is in its back buffer after Render(); rows bottom to top.
  m.window->GetPixelData(0, 0, w - 1, h - 1, 0, m.readback, 0);
  if (m.readback->GetNumberOfTuples() != static_cast<vtkIdType>(w) * h)
    throw Error("reading the rendered picture back failed (" + std::to_string(m.readback->GetNumberOfTuples()) +
                " pixels instead of " + std::to_string(w * h) + ")");
  if (image.width != w || image.height != h) image = RgbImage(w, h);
  const std::uint8_t* in = m.readback->GetPointer(0);
  const std::size_t row_bytes = static_cast<std::size_t>(w) * 3;
  for (int y = 0; y < h; ++y) std::memcpy(image.Pixel(0, y), in + static_cast<std::size_t>(h - 1 - y) * row_bytes, row_bytes);
}

Eigen::Vector2d FaceRenderer::PixelOf(const Eigen::Vector3d& point_mm) const {
  vtkRenderer* renderer = impl_->renderer;
  renderer->SetWorldPoint(point_mm.x(), point_mm.y(), point_mm.z(), 1.0);
  renderer->WorldToDisplay();
  double display[3];
  renderer->GetDisplayPoint(display);
  return {display[0], impl_->settings.height - display[1]};
}

const face::FaceDeformer& FaceRenderer::deformer() const { return impl_->deformer; }
const RenderSettings& FaceRenderer::settings() const { return impl_->settings; }

}  // namespace facecap::render
