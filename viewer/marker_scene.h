#pragma once
// The VTK side of the 3D view: marker spheres coloured by state (reference markers as cubes),
// the selected marker's halo, optional name labels, the head frame's axes, a surface triangulated
// over the facial markers and motion trails. Owns VTK objects only; the Qt widget (MarkerView)
// decides what to show and when.
#include <array>
#include <memory>
#include <vector>

#include "core/marker_layout.h"
#include "viewer/frame_geometry.h"

class vtkRenderer;

namespace facecap::viewer {

struct SceneOptions {
  bool labels = false;
  bool trails = false;   // all markers' paths over the last trail_s
  bool surface = true;
  bool axes = true;
  bool markers = true;
  double trail_s = 0.5;
  double marker_radius_mm = 2.5;
};

// Colours (0–255 RGB) by state; reference markers that are measured get their own colour.
std::array<unsigned char, 3> StateColor(MarkerState state, bool reference);
inline constexpr std::array<unsigned char, 3> kSelectedColor = {255, 235, 60};

// Triangles over the facial markers of `take` (indices into the take's markers): Delaunay in the
// frontal (x, y) plane of the layout's neutral face, without triangles longer than
// `max_edge_mm` and without those spanning the mouth opening (upper and lower lip points). A take
// with a layout marker more than once (a synthesised face beside its recording) gets one surface
// per copy: the first copies of the markers form one face, the second copies the next.
std::vector<std::array<int, 3>> FaceTriangles(const TakeData& take, const core::MarkerLayout& layout,
                                              double max_edge_mm = 55.0);

// Channel c (0 r, 1 g, 2 b) of the colour of point i of an n-point motion trail, oldest first:
// from a quarter of the way between the background's middle and the trail colour (old) to the full
// trail colour (now). Trails are opaque and fade by colour: a translucent actor cost a whole
// translucent render pass per frame.
unsigned char TrailShade(std::size_t i, std::size_t n, int c);

class MarkerScene {
 public:
  explicit MarkerScene(vtkRenderer* renderer);
  ~MarkerScene();
  MarkerScene(const MarkerScene&) = delete;
  MarkerScene& operator=(const MarkerScene&) = delete;

  // A new take (or none): names for labels, roles, the face triangulation.
  void SetTake(const TakeData* take, const core::MarkerLayout* layout);
  void Update(const FramePoints& points, int selected, const SceneOptions& options);
  // Looks at the face from the front (head +z) when the head pose is known, else VTK's default.
  void ResetCamera(const FramePoints& points);
  int triangle_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facecap::viewer
