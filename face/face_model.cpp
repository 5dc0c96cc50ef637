#include "face/face_model.h"

#include "core/data_dir.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/json_fields.h"
#include "core/io/json_text.h"

namespace facecap::face {

FaceModel LoadFaceModel(const std::filesystem::path& folder) {
  const std::filesystem::path rig_path = folder / "rig.json";
  const std::string rig_text = io::ReadFileBytes(rig_path);
  // The mesh comes first (the rig's vertex indices are checked against it), so read its name alone.
  const nlohmann::json json = io::ParseJson(rig_text, rig_path.string());
  const io::JsonFields root(json, rig_path.string(), "face rig");
  const std::string mesh_name = root.String("mesh", "face.obj");
  if (mesh_name.empty() || mesh_name.find('/') != std::string::npos || mesh_name == "." || mesh_name == "..")
    throw FormatError(rig_path.string(), {}, "face rig field \"mesh\": a file name beside the rig (no folders), found \"" + mesh_name + "\"");
  FaceModel model;
  model.mesh = ReadObj(folder / mesh_name);
  model.rig = RigFromJson(rig_text, rig_path.string(), model.mesh.vertex_count());
  return model;
}

std::filesystem::path ShippedFaceDir() { return core::DataFile("faces/mediapipe"); }

}  // namespace facecap::face
