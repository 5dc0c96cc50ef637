# The talking head's face: mesh, rig (model description), preparation and FAP deformation.
# Depends on core only (Eigen); no Qt, no VTK.
facecap_add_library(facecap_face
  SOURCES face_mesh.cpp mesh_topology.cpp face_rig.cpp face_model.cpp face_weights.cpp face_deformer.cpp face_slide.cpp
          face_parts.cpp face_landmarks.cpp face_prepare.cpp mesh_checks.cpp
  DEPS facecap_core)
