#include "viewer/marker_scene.h"

#include <cmath>
#include <map>
#include <set>

#include <vtkActor.h>
#include <vtkActor2D.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCubeSource.h>
#include <vtkDelaunay2D.h>
#include <vtkGlyph3DMapper.h>
#include <vtkLabeledDataMapper.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderStepsPass.h>
#include <vtkRenderer.h>
#include <vtkSphereSource.h>
#include <vtkStringArray.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

namespace facecap::viewer {

std::array<unsigned char, 3> StateColor(MarkerState state, bool reference) {
  switch (state) {
    case MarkerState::kMeasured: return reference ? std::array<unsigned char, 3>{70, 140, 255} : std::array<unsigned char, 3>{60, 220, 90};
    case MarkerState::kFilled: return {255, 150, 30};
    case MarkerState::kEdited: return {230, 70, 230};
    case MarkerState::kInvalid: return {140, 140, 140};
    case MarkerState::kMissing: return {90, 90, 90};
  }
  return {255, 255, 255};
}

namespace {

// Delaunay over one face: `facial` are take markers of distinct layout markers.
void TriangulateFace(const std::vector<int>& facial, const TakeData& take, const core::MarkerLayout& layout,
                     double max_edge_mm, std::vector<std::array<int, 3>>& triangles) {
  if (facial.size() < 3) return;
  vtkNew<vtkPoints> points;
  for (int m : facial) {
    const Eigen::Vector3d& p = *layout.markers[take.layout_index[m]].neutral_mm;
    points->InsertNextPoint(p.x(), p.y(), 0.0);
  }
  vtkNew<vtkPolyData> input;
  input->SetPoints(points);
  vtkNew<vtkDelaunay2D> delaunay;
  delaunay->SetInputData(input);
  delaunay->Update();
  vtkPolyData* output = delaunay->GetOutput();
  // Lip contour points (MPEG-4 group 8): a triangle with an upper and a lower lip point and only
  // lip points covers the mouth opening, which must stay open.
  auto lip_side = [&](int m) {
    const std::string& fp = layout.markers[take.layout_index[m]].feature_point;
    static const std::set<std::string> upper{"8.1", "8.5", "8.6", "8.9", "8.10"}, lower{"8.2", "8.7", "8.8"}, corner{"8.3", "8.4"};
    return upper.count(fp) ? 1 : lower.count(fp) ? -1 : corner.count(fp) ? 2 : 0;
  };
  vtkIdType count = 0;
  const vtkIdType* ids = nullptr;
  output->GetPolys()->InitTraversal();
  while (output->GetPolys()->GetNextCell(count, ids)) {
    if (count != 3) continue;
    std::array<int, 3> triangle{facial[ids[0]], facial[ids[1]], facial[ids[2]]};
    double longest = 0.0;
    for (int k = 0; k < 3; ++k) {
      const auto& a = *layout.markers[take.layout_index[triangle[k]]].neutral_mm;
      const auto& b = *layout.markers[take.layout_index[triangle[(k + 1) % 3]]].neutral_mm;
      longest = std::max(longest, (a - b).head<2>().norm());
    }
    if (longest > max_edge_mm) continue;
    int upper = 0, lower = 0, lips = 0;
    for (int m : triangle) {
      const int side = lip_side(m);
      upper += side == 1;
      lower += side == -1;
      lips += side != 0;
    }
    if (lips == 3 && upper > 0 && lower > 0) continue;
    triangles.push_back(triangle);
  }
}

}  // namespace

std::vector<std::array<int, 3>> FaceTriangles(const TakeData& take, const core::MarkerLayout& layout, double max_edge_mm) {
  // Take markers with a neutral position, one face per copy of a layout marker: a synthesised
  // face shown beside its recording has every marker twice, and each copy gets its own surface.
  std::vector<std::vector<int>> faces;
  std::map<int, std::size_t> copies;  // layout index → take markers seen with it
  for (int m = 0; m < take.lab.marker_count(); ++m) {
    const int i = take.layout_index[m];
    if (i < 0 || take.roles[m] != core::MarkerRole::kFacial || !layout.markers[i].neutral_mm) continue;
    const std::size_t copy = copies[i]++;
    if (copy >= faces.size()) faces.resize(copy + 1);
    faces[copy].push_back(m);
  }
  std::vector<std::array<int, 3>> triangles;
  for (const std::vector<int>& facial : faces) TriangulateFace(facial, take, layout, max_edge_mm, triangles);
  return triangles;
}

unsigned char TrailShade(std::size_t i, std::size_t n, int c) {
  constexpr double kBackground[3] = {0.14, 0.155, 0.19}, kTrail[3] = {0.8, 0.8, 0.85};
  const double age = n > 1 ? static_cast<double>(i) / static_cast<double>(n - 1) : 1.0;
  const double value = kBackground[c] + (kTrail[c] - kBackground[c]) * (0.25 + 0.75 * age);
  return static_cast<unsigned char>(std::lround(255.0 * value));
}

struct MarkerScene::Impl {
  vtkRenderer* renderer = nullptr;
  const TakeData* take = nullptr;
  std::vector<std::array<int, 3>> triangles;

  vtkNew<vtkPolyData> spheres, cubes, selected, label_points, surface, trails, axes;
  vtkNew<vtkSphereSource> sphere_source, halo_source;
  vtkNew<vtkCubeSource> cube_source;
  vtkNew<vtkGlyph3DMapper> sphere_mapper, cube_mapper, halo_mapper;
  vtkNew<vtkActor> sphere_actor, cube_actor, halo_actor, surface_actor, trail_actor, axes_actor;
  vtkNew<vtkPolyDataMapper> surface_mapper, trail_mapper, axes_mapper;
  vtkNew<vtkLabeledDataMapper> label_mapper;
  vtkNew<vtkActor2D> label_actor;

  void SetupGlyphs(vtkPolyData* data, vtkGlyph3DMapper* mapper, vtkActor* actor, vtkAlgorithmOutput* source) {
    vtkNew<vtkPoints> points;
    data->SetPoints(points);
    vtkNew<vtkUnsignedCharArray> colors;
    colors->SetName("colors");
    colors->SetNumberOfComponents(3);
    data->GetPointData()->SetScalars(colors);
    mapper->SetInputData(data);
    mapper->SetSourceConnection(source);
    mapper->ScalingOff();
    mapper->SetColorModeToDirectScalars();
    mapper->SetScalarModeToUsePointData();
    actor->SetMapper(mapper);
    actor->GetProperty()->SetSpecular(0.3);
    actor->GetProperty()->SetSpecularPower(20);
    renderer->AddActor(actor);
  }
};

MarkerScene::MarkerScene(vtkRenderer* renderer) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.renderer = renderer;
  renderer->GradientBackgroundOn();
  // The standard passes with plain alpha blending for the one translucent actor (the face
  // surface): VTK's default order-independent translucency took 4–5 ms of a 9 ms live-view frame
  // on Mesa's software renderer (median 7–9.6 → 4.5–4.7 ms, bench_studio_stalls), and a single
  // surface seen from the front needs no sorting.
  vtkNew<vtkRenderStepsPass> steps;
  renderer->SetPass(steps);
  renderer->SetBackground(0.08, 0.09, 0.11);
  renderer->SetBackground2(0.20, 0.22, 0.27);

  s.sphere_source->SetThetaResolution(16);
  s.sphere_source->SetPhiResolution(12);
  s.SetupGlyphs(s.spheres, s.sphere_mapper, s.sphere_actor, s.sphere_source->GetOutputPort());
  s.SetupGlyphs(s.cubes, s.cube_mapper, s.cube_actor, s.cube_source->GetOutputPort());
  s.halo_source->SetThetaResolution(16);
  s.halo_source->SetPhiResolution(12);
  s.SetupGlyphs(s.selected, s.halo_mapper, s.halo_actor, s.halo_source->GetOutputPort());
  s.halo_actor->GetProperty()->SetRepresentationToWireframe();
  s.halo_actor->GetProperty()->LightingOff();

  vtkNew<vtkPoints> surface_points;
  s.surface->SetPoints(surface_points);
  vtkNew<vtkCellArray> polys;
  s.surface->SetPolys(polys);
  s.surface_mapper->SetInputData(s.surface);
  s.surface_actor->SetMapper(s.surface_mapper);
  s.surface_actor->GetProperty()->SetColor(0.93, 0.78, 0.68);
  s.surface_actor->GetProperty()->SetOpacity(0.35);
  s.surface_actor->GetProperty()->EdgeVisibilityOn();
  s.surface_actor->GetProperty()->SetEdgeColor(0.75, 0.6, 0.5);
  s.surface_actor->GetProperty()->BackfaceCullingOff();
  renderer->AddActor(s.surface_actor);

  vtkNew<vtkPoints> trail_points;
  s.trails->SetPoints(trail_points);
  vtkNew<vtkCellArray> lines;
  s.trails->SetLines(lines);
  s.trail_mapper->SetInputData(s.trails);
  s.trail_mapper->SetColorModeToDirectScalars();
  s.trail_mapper->SetScalarModeToUsePointData();
  s.trail_actor->SetMapper(s.trail_mapper);
  // Opaque, fading into the background colour with age: a translucent trail actor sent every
  // frame through VTK's translucent pass (300 markers: 24 → 16 ms per frame in software GL).
  s.trail_actor->GetProperty()->LightingOff();
  renderer->AddActor(s.trail_actor);

  // Head-frame axes: x red, y green, z blue, 50 mm, placed by the actor's matrix.
  vtkNew<vtkPoints> axis_points;
  axis_points->InsertNextPoint(0, 0, 0);
  axis_points->InsertNextPoint(50, 0, 0);
  axis_points->InsertNextPoint(0, 50, 0);
  axis_points->InsertNextPoint(0, 0, 50);
  vtkNew<vtkCellArray> axis_lines;
  vtkNew<vtkUnsignedCharArray> axis_colors;
  axis_colors->SetNumberOfComponents(3);
  const unsigned char rgb[3][3] = {{230, 60, 60}, {60, 200, 60}, {70, 110, 255}};
  for (vtkIdType a = 0; a < 3; ++a) {
    const vtkIdType line[2] = {0, a + 1};
    axis_lines->InsertNextCell(2, line);
    axis_colors->InsertNextTypedTuple(rgb[a]);
  }
  s.axes->SetPoints(axis_points);
  s.axes->SetLines(axis_lines);
  s.axes->GetCellData()->SetScalars(axis_colors);
  s.axes_mapper->SetInputData(s.axes);
  s.axes_mapper->SetColorModeToDirectScalars();
  s.axes_actor->SetMapper(s.axes_mapper);
  s.axes_actor->GetProperty()->SetLineWidth(3);
  s.axes_actor->GetProperty()->LightingOff();
  renderer->AddActor(s.axes_actor);

  vtkNew<vtkPoints> label_points;
  s.label_points->SetPoints(label_points);
  vtkNew<vtkStringArray> names;
  names->SetName("names");
  s.label_points->GetPointData()->AddArray(names);
  s.label_mapper->SetInputData(s.label_points);
  s.label_mapper->SetLabelModeToLabelFieldData();
  s.label_mapper->SetFieldDataName("names");
  s.label_mapper->GetLabelTextProperty()->SetFontSize(12);
  s.label_mapper->GetLabelTextProperty()->SetColor(0.95, 0.95, 0.95);
  s.label_mapper->GetLabelTextProperty()->ShadowOn();
  s.label_mapper->GetLabelTextProperty()->BoldOff();
  s.label_actor->SetMapper(s.label_mapper);
  renderer->AddActor2D(s.label_actor);
}

MarkerScene::~MarkerScene() = default;

int MarkerScene::triangle_count() const { return static_cast<int>(impl_->triangles.size()); }

void MarkerScene::SetTake(const TakeData* take, const core::MarkerLayout* layout) {
  impl_->take = take;
  impl_->triangles.clear();
  if (take && layout) impl_->triangles = FaceTriangles(*take, *layout);
}

void MarkerScene::Update(const FramePoints& frame, int selected, const SceneOptions& options) {
  Impl& s = *impl_;
  const TakeData* take = s.take;
  const int markers = take ? static_cast<int>(frame.positions.size()) : 0;
  s.sphere_source->SetRadius(options.marker_radius_mm);
  // Hundreds of markers are small on screen: coarser spheres keep software GL near 60 fps.
  const int resolution = markers > 100 ? 8 : 16;
  if (s.sphere_source->GetThetaResolution() != resolution) {
    s.sphere_source->SetThetaResolution(resolution);
    s.sphere_source->SetPhiResolution(resolution * 3 / 4);
  }
  s.cube_source->SetXLength(2.6 * options.marker_radius_mm);
  s.cube_source->SetYLength(2.6 * options.marker_radius_mm);
  s.cube_source->SetZLength(2.6 * options.marker_radius_mm);
  s.halo_source->SetRadius(options.marker_radius_mm * 2.0);

  auto* sphere_points = s.spheres->GetPoints();
  auto* cube_points = s.cubes->GetPoints();
  auto* sphere_colors = vtkUnsignedCharArray::SafeDownCast(s.spheres->GetPointData()->GetScalars());
  auto* cube_colors = vtkUnsignedCharArray::SafeDownCast(s.cubes->GetPointData()->GetScalars());
  auto* label_points = s.label_points->GetPoints();
  auto* names = vtkStringArray::SafeDownCast(s.label_points->GetPointData()->GetAbstractArray("names"));
  sphere_points->Reset();
  cube_points->Reset();
  sphere_colors->Reset();
  cube_colors->Reset();
  label_points->Reset();
  names->Reset();
  for (int m = 0; m < markers; ++m) {
    if (frame.states[m] == MarkerState::kMissing) continue;  // no position: hidden
    const bool reference = take->roles[m] == core::MarkerRole::kReference;
    const auto color = StateColor(frame.states[m], reference);
    const Eigen::Vector3f& p = frame.positions[m];
    (reference ? cube_points : sphere_points)->InsertNextPoint(p.x(), p.y(), p.z());
    (reference ? cube_colors : sphere_colors)->InsertNextTypedTuple(color.data());
    if (options.labels) {
      label_points->InsertNextPoint(p.x() + options.marker_radius_mm, p.y() + options.marker_radius_mm, p.z());
      names->InsertNextValue(take->lab.marker_names[m]);
    }
  }
  for (vtkPolyData* data : {s.spheres.Get(), s.cubes.Get(), s.label_points.Get()}) {
    data->GetPoints()->Modified();
    data->GetPointData()->Modified();
    data->Modified();
  }
  s.sphere_actor->SetVisibility(options.markers);
  s.cube_actor->SetVisibility(options.markers);
  s.label_actor->SetVisibility(options.labels && options.markers);

  auto* halo_points = s.selected->GetPoints();
  auto* halo_colors = vtkUnsignedCharArray::SafeDownCast(s.selected->GetPointData()->GetScalars());
  halo_points->Reset();
  halo_colors->Reset();
  if (selected >= 0 && selected < markers && frame.states[selected] != MarkerState::kMissing) {
    const Eigen::Vector3f& p = frame.positions[selected];
    halo_points->InsertNextPoint(p.x(), p.y(), p.z());
    halo_colors->InsertNextTypedTuple(kSelectedColor.data());
  }
  halo_points->Modified();
  s.selected->Modified();

  // Surface over the facial markers; a triangle with a missing corner is left out this frame.
  auto* surface_points = s.surface->GetPoints();
  surface_points->SetNumberOfPoints(markers);
  for (int m = 0; m < markers; ++m) {
    const Eigen::Vector3f& p = frame.positions[m];
    const bool present = frame.states[m] != MarkerState::kMissing;
    surface_points->SetPoint(m, present ? p.x() : 0.0, present ? p.y() : 0.0, present ? p.z() : 0.0);
  }
  vtkNew<vtkCellArray> polys;
  if (options.surface)
    for (const auto& t : s.triangles) {
      if (t[0] >= markers || t[1] >= markers || t[2] >= markers) continue;
      if (frame.states[t[0]] == MarkerState::kMissing || frame.states[t[1]] == MarkerState::kMissing ||
          frame.states[t[2]] == MarkerState::kMissing)
        continue;
      const vtkIdType ids[3] = {t[0], t[1], t[2]};
      polys->InsertNextCell(3, ids);
    }
  s.surface->SetPolys(polys);
  surface_points->Modified();
  s.surface->Modified();
  s.surface_actor->SetVisibility(options.surface && !s.triangles.empty());

  // Trails: each marker's path over the last trail_s.
  vtkNew<vtkPoints> trail_points;
  vtkNew<vtkCellArray> lines;
  vtkNew<vtkUnsignedCharArray> trail_colors;
  trail_colors->SetNumberOfComponents(3);
  if (options.trails && take) {
    const auto span = static_cast<std::int64_t>(options.trail_s * take->rate_hz());
    std::vector<vtkIdType> ids;
    for (int m = 0; m < markers; ++m) {
      const auto path = TrailPoints(*take, m, frame.frame - span, frame.frame + 1, frame.coordinates);
      if (path.size() < 2) continue;
      ids.clear();
      for (std::size_t i = 0; i < path.size(); ++i) {
        ids.push_back(trail_points->InsertNextPoint(path[i].x(), path[i].y(), path[i].z()));
        const unsigned char rgb[3] = {TrailShade(i, path.size(), 0), TrailShade(i, path.size(), 1),
                                      TrailShade(i, path.size(), 2)};
        trail_colors->InsertNextTypedTuple(rgb);
      }
      lines->InsertNextCell(static_cast<vtkIdType>(ids.size()), ids.data());
    }
  }
  s.trails->SetPoints(trail_points);
  s.trails->SetLines(lines);
  s.trails->GetPointData()->SetScalars(trail_colors);
  s.trails->Modified();
  s.trail_actor->SetVisibility(options.trails);

  vtkNew<vtkMatrix4x4> matrix;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) matrix->SetElement(r, c, frame.head_in_view.matrix()(r, c));
  s.axes_actor->SetUserMatrix(matrix);
  s.axes_actor->SetVisibility(options.axes && frame.pose_valid);
}

void MarkerScene::ResetCamera(const FramePoints& frame) {
  Impl& s = *impl_;
  vtkCamera* camera = s.renderer->GetActiveCamera();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  int present = 0;
  for (std::size_t m = 0; m < frame.positions.size(); ++m)
    if (frame.states[m] != MarkerState::kMissing) {
      centre += frame.positions[m].cast<double>();
      ++present;
    }
  if (present > 0) centre /= present;
  Eigen::Vector3d forward(0, 0, 1), up(0, 1, 0);
  if (frame.pose_valid) {
    forward = frame.head_in_view.linear() * forward;
    up = frame.head_in_view.linear() * up;
  } else {
    forward = Eigen::Vector3d(0, -1, 0);  // lab data without a head: look along +y, z up (QTM's default)
    up = Eigen::Vector3d(0, 0, 1);
  }
  camera->SetFocalPoint(centre.data());
  const Eigen::Vector3d position = centre + 500.0 * forward;
  camera->SetPosition(position.data());
  camera->SetViewUp(up.data());
  s.renderer->ResetCamera();
  camera->Zoom(1.3);  // ResetCamera leaves room for a sphere around the bounds; a face is flatter
  s.renderer->ResetCameraClippingRange();
}

}  // namespace facecap::viewer
