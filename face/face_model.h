#pragma once
// A rigged face on disk: a folder with the mesh (face.obj, or the rig's "mesh") and rig.json.
#include <filesystem>

#include "face/face_mesh.h"
#include "face/face_rig.h"

namespace facecap::face {

struct FaceModel {
  FaceMesh mesh;
  FaceRig rig;
};

// Reads `folder`/rig.json and the mesh it names. Throws IoError (missing files) and FormatError
// naming the file and line or field.
FaceModel LoadFaceModel(const std::filesystem::path& folder);

// The face facecap ships: <data>/faces/mediapipe (core::DataDir()).
std::filesystem::path ShippedFaceDir();

}  // namespace facecap::face
