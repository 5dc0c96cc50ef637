#include "render/face_scene.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkLightKit.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>

#include "core/error.h"
#include "render/vertex_normals.h"

namespace facecap::render {
namespace {

constexpr double kViewAngleDeg = 20.0;      // a portrait lens: little perspective distortion
constexpr double kMargin = 0.08;            // of the face's extent on every side
constexpr double kThreeQuarterDeg = 35.0;  // camera turned toward the face's left (+x)

void Apply(const Material& material, vtkProperty* property) {
  property->SetColor(material.colour[0], material.colour[1], material.colour[2]);
  property->SetAmbient(material.ambient);
  property->SetDiffuse(material.diffuse);
  property->SetSpecular(material.specular);
  property->SetSpecularPower(material.specular_power);
  property->SetInterpolationToPhong();
}

}  // namespace

FaceScene::FaceScene(const face::FaceMesh& mesh, const face::FaceRig& rig, const FaceLook& look)
    : look_(look), triangles_(mesh.triangles) {
  look_.Check();
  const int n = mesh.vertex_count();
  if (n == 0 || mesh.triangle_count() == 0) throw Error("the face mesh has no triangles to render");

  // Framing from the neutral skin (the parts behind it do not change what the camera must see).
  Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d high = -low;
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    if (mesh.parts[static_cast<std::size_t>(t)] != face::FacePart::kSkin) continue;
    for (int v : mesh.triangles[static_cast<std::size_t>(t)]) {
      low = low.cwiseMin(mesh.vertices[static_cast<std::size_t>(v)]);
      high = high.cwiseMax(mesh.vertices[static_cast<std::size_t>(v)]);
    }
  }
  if (!low.allFinite()) throw Error("the face mesh has no skin triangles to frame the camera on");
  centre_mm_ = 0.5 * (low + high);
  half_size_mm_ = 0.5 * (high - low);

  points_ = vtkSmartPointer<vtkPoints>::New();
  points_->SetDataTypeToFloat();
  points_->SetNumberOfPoints(n);
  normal_array_ = vtkSmartPointer<vtkFloatArray>::New();
  normal_array_->SetName("Normals");
  normal_array_->SetNumberOfComponents(3);
  normal_array_->SetNumberOfTuples(n);
  auto colours = vtkSmartPointer<vtkUnsignedCharArray>::New();
  colours->SetName("Colours");
  colours->SetNumberOfComponents(3);
  colours->SetNumberOfTuples(n);
  const auto surface_colours = SurfaceColours(mesh, rig, look_);
  std::memcpy(colours->GetPointer(0), surface_colours.data(), surface_colours.size() * 3);

  std::array<vtkSmartPointer<vtkCellArray>, face::kFacePartCount> cells;
  for (auto& c : cells) c = vtkSmartPointer<vtkCellArray>::New();
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    const auto& tri = mesh.triangles[static_cast<std::size_t>(t)];
    const vtkIdType ids[3] = {tri[0], tri[1], tri[2]};
    cells[static_cast<int>(mesh.parts[static_cast<std::size_t>(t)])]->InsertNextCell(3, ids);
  }
  for (int p = 0; p < face::kFacePartCount; ++p) {
    if (cells[static_cast<std::size_t>(p)]->GetNumberOfCells() == 0) continue;
    const auto part = static_cast<face::FacePart>(p);
    auto data = vtkSmartPointer<vtkPolyData>::New();
    data->SetPoints(points_);
    data->SetPolys(cells[static_cast<std::size_t>(p)]);
    data->GetPointData()->SetNormals(normal_array_);
    // The surface carries its painted colours per vertex; the other parts are one colour each.
    const bool painted = face::IsSurface(part);
    if (painted) data->GetPointData()->SetScalars(colours);
    part_data_[static_cast<std::size_t>(p)] = data;

    auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper->SetInputData(data);
    mapper->SetScalarVisibility(painted);
    mapper->SetColorModeToDirectScalars();
    auto actor = vtkSmartPointer<vtkActor>::New();
    actor->SetMapper(mapper);
    Apply(look_.parts[static_cast<std::size_t>(p)], actor->GetProperty());
    if (part == face::FacePart::kSkin) {
      auto back = vtkSmartPointer<vtkProperty>::New();
      Apply(Material{look_.back_face, 0.2, 0.6, 0.0, 1.0}, back);
      actor->SetBackfaceProperty(back);
    }
    actors_.push_back(actor);
  }

  lights_ = vtkSmartPointer<vtkLightKit>::New();
  lights_->SetKeyLightIntensity(0.85);
  lights_->SetKeyLightElevation(40.0);
  lights_->SetKeyLightAzimuth(20.0);
  lights_->SetKeyToFillRatio(2.5);
  lights_->SetKeyToHeadRatio(3.5);

  Eigen::Matrix3Xf neutral(3, n);
  for (int v = 0; v < n; ++v) neutral.col(v) = mesh.vertices[static_cast<std::size_t>(v)].cast<float>();
  SetVertices(neutral);
}

FaceScene::~FaceScene() = default;

vtkPolyData* FaceScene::part_data(face::FacePart part) const { return part_data_[static_cast<std::size_t>(part)]; }

void FaceScene::AddTo(vtkRenderer* renderer) const {
  for (const auto& actor : actors_) renderer->AddActor(actor);
  lights_->AddLightsToRenderer(renderer);
  renderer->SetBackground(look_.background[0], look_.background[1], look_.background[2]);
}

void FaceScene::RemoveFrom(vtkRenderer* renderer) const {
  for (const auto& actor : actors_) renderer->RemoveActor(actor);
}

void FaceScene::SetVertices(const Eigen::Matrix3Xf& vertices) {
  FACECAP_CHECK(vertices.cols() == points_->GetNumberOfPoints());
  // Column-major 3 × N floats are x y z triples, the layout of VTK's arrays.
  auto* xyz = vtkFloatArray::SafeDownCast(points_->GetData());
  std::memcpy(xyz->GetPointer(0), vertices.data(), sizeof(float) * 3 * static_cast<std::size_t>(vertices.cols()));
  xyz->Modified();
  points_->Modified();
  ComputeVertexNormals(vertices, triangles_, normals_);
  std::memcpy(normal_array_->GetPointer(0), normals_.data(), sizeof(float) * 3 * static_cast<std::size_t>(normals_.cols()));
  normal_array_->Modified();
  for (const auto& data : part_data_)
    if (data) data->Modified();
}

void FaceScene::SetUpCamera(vtkCamera* camera, View view, double aspect) const {
  const double half_angle = 0.5 * kViewAngleDeg * M_PI / 180.0;
  const double half_height = half_size_mm_.y() * (1.0 + 2.0 * kMargin);
  const double half_width = std::max(half_size_mm_.x(), half_size_mm_.z()) * (1.0 + 2.0 * kMargin);
  const double distance =
      std::max(half_height / std::tan(half_angle), half_width / (std::tan(half_angle) * std::max(aspect, 1e-3))) +
      half_size_mm_.z();
  const double azimuth = view == View::kThreeQuarter ? kThreeQuarterDeg * M_PI / 180.0 : 0.0;
  const Eigen::Vector3d direction(std::sin(azimuth), 0.0, std::cos(azimuth));
  const Eigen::Vector3d position = centre_mm_ + distance * direction;
  camera->SetFocalPoint(centre_mm_.x(), centre_mm_.y(), centre_mm_.z());
  camera->SetPosition(position.x(), position.y(), position.z());
  camera->SetViewUp(0.0, 1.0, 0.0);
  camera->SetViewAngle(kViewAngleDeg);
  // Deep enough for any head rotation about a pivot below the face.
  const double reach = 3.0 * half_size_mm_.norm();
  camera->SetClippingRange(std::max(1.0, distance - reach), distance + reach);
}

}  // namespace facecap::render
