#pragma once
// The talking head as VTK props: one actor per face part (skin with painted lips and brows, inner
// lips, mouth bowl, teeth, eye whites, irises, pupils) over one shared point set, its lights and
// its two camera views. FaceRenderer draws it offscreen; the studio can put the same actors in its
// own renderer (a vtkGenericOpenGLRenderWindow view) and call SetVertices per frame.
#include <array>
#include <vector>

#include <Eigen/Core>
#include <vtkSmartPointer.h>

#include "face/face_mesh.h"
#include "face/face_rig.h"
#include "render/face_look.h"

class vtkActor;
class vtkCamera;
class vtkFloatArray;
class vtkLightKit;
class vtkPoints;
class vtkPolyData;
class vtkRenderer;

namespace facecap::render {

class FaceScene {
 public:
  // `mesh` gives triangles and parts (and the neutral shape the camera is framed on); `rig` the
  // lip contours and brow points the paint follows. Throws OptionsError for a bad `look`.
  FaceScene(const face::FaceMesh& mesh, const face::FaceRig& rig, const FaceLook& look = {});
  ~FaceScene();
  FaceScene(const FaceScene&) = delete;
  FaceScene& operator=(const FaceScene&) = delete;

  // Adds the actors and the scene's lights (a key/fill/back light kit) to `renderer` and sets
  // its background to the look's. RemoveFrom takes the actors away again (lights stay).
  void AddTo(vtkRenderer* renderer) const;
  void RemoveFrom(vtkRenderer* renderer) const;

  // New vertex positions (3 × vertex_count, mm, head frame) and their smooth normals.
  void SetVertices(const Eigen::Matrix3Xf& vertices);

  // Places `camera` for `view` so the neutral face fills a viewport of `aspect` (width / height)
  // with a margin; the framing does not depend on the frame, so a video does not breathe.
  void SetUpCamera(vtkCamera* camera, View view, double aspect) const;

  const std::vector<vtkSmartPointer<vtkActor>>& actors() const { return actors_; }
  // The geometry of one part (nullptr when the mesh has none): shares the points and normals.
  vtkPolyData* part_data(face::FacePart part) const;
  const FaceLook& look() const { return look_; }

 private:
  FaceLook look_;
  std::vector<std::array<int, 3>> triangles_;
  Eigen::Vector3d centre_mm_;     // of the neutral skin's bounding box
  Eigen::Vector3d half_size_mm_;  // half its extent
  Eigen::Matrix3Xf normals_;
  vtkSmartPointer<vtkPoints> points_;
  vtkSmartPointer<vtkFloatArray> normal_array_;
  std::array<vtkSmartPointer<vtkPolyData>, face::kFacePartCount> part_data_;
  std::vector<vtkSmartPointer<vtkActor>> actors_;
  vtkSmartPointer<vtkLightKit> lights_;
};

}  // namespace facecap::render
