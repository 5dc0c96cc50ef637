#pragma once
// The 3D view panel: the VTK widget with the marker scene, its display options, lab/head frame
// choice, and picking (a click selects the nearest marker within a few pixels of the cursor, in
// StudioContext, so every panel follows).
#include <memory>
#include <optional>

#include <QImage>
#include <QPointF>
#include <QWidget>

#include "viewer/frame_geometry.h"
#include "viewer/marker_scene.h"

class QCheckBox;
class QComboBox;
class QLabel;

namespace facecap::viewer {

class StudioContext;
class VtkGlWidget;

class MarkerView : public QWidget {
  Q_OBJECT

 public:
  explicit MarkerView(StudioContext* context, QWidget* parent = nullptr);
  ~MarkerView() override;

  VtkGlWidget* gl_widget() const { return gl_; }
  SceneOptions& options() { return options_; }
  void SetOptions(const SceneOptions& options);
  // Where marker `marker` is drawn now, in gl_widget() coordinates; nullopt when hidden or before
  // the first render (tests click there).
  std::optional<QPointF> ProjectMarker(int marker) const;
  // The marker drawn nearest to `position` within `radius_px`, or -1.
  int PickMarker(const QPointF& position, double radius_px = 12.0) const;
  const FramePoints& frame_points() const { return points_; }
  int triangle_count() const { return scene_->triangle_count(); }
  void ResetCamera();
  // Renders frame `frame` of the open take with the current camera and options into an image of
  // the GL widget's size, leaving the view as it was (video export; UI thread only).
  // `show_selection`: the selected marker's halo as on screen; without it the frame shows the take
  // alone (video export).
  QImage RenderFrame(std::int64_t frame, bool show_selection = true);

 private:
  void OnTakeOpened();
  void Refresh();

  StudioContext* context_;
  VtkGlWidget* gl_;
  std::unique_ptr<MarkerScene> scene_;
  SceneOptions options_;
  FramePoints points_;
  QCheckBox *labels_, *trails_, *surface_, *axes_;
  QComboBox* coordinates_;
  QLabel* info_;
};

}  // namespace facecap::viewer
