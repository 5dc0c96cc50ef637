#pragma once
// The face preparation step (docs/face-model.md, "Preparing the shipped face"): from MediaPipe's
// canonical face mesh (468 vertices, cm) to a rigged talking-head face in the MPEG-4 head frame:
//  1. landmark checks: the indices the step relies on are verified against the geometry;
//  2. units and frame: cm → mm; MediaPipe's canonical axes are already the MPEG-4 head frame's
//     (+x the face's left, +y up, +z out of the face); the origin moves to the midpoint of the
//     face-oval landmarks 234 / 454 in front of the ears, where facecap's head frame has its origin
//     (midway between the ear markers);
//  3. lips closed to a 1 mm slit (the canonical mouth stands about 5 mm open once cut), then cuts: the triangles that close the mouth (inside the inner-lip contour) and the eyes (inside
//     the lid margins) are removed;
//  4. two steps of Loop subdivision of the skin (852 → 13 632 triangles; landmark indices keep
//     their vertices);
//  5. parts: the inner lip surface, a dark mouth bowl, upper and lower teeth, two eyeballs;
//  6. MPEG-4 feature points (rules in face_landmarks.cpp, written into the rig) and the face's FAPU;
//  7. the rig: FAP radii, jaw, eyes, head pivot.
// Deterministic: the same source gives byte-identical face.obj and rig.json.
#include <filesystem>
#include <string>

#include "face/face_mesh.h"
#include "face/face_rig.h"

namespace facecap::face {

struct PreparedFace {
  FaceMesh mesh;
  FaceRig rig;
};

// Throws Error when `source` is not the 468-vertex, 898-triangle canonical mesh or a landmark
// check fails (the message says which).
PreparedFace PrepareFace(const FaceMesh& source, const std::string& source_name);

// The files of a prepared face in `folder` (created): face.obj, rig.json, NOTICE, and LICENSE
// copied from `license` (the source's licence file). Throws IoError.
void WritePreparedFace(const PreparedFace& face, const std::filesystem::path& folder, const std::filesystem::path& license);

// The NOTICE line(s) written beside a prepared face (Apache-2.0 §4).
std::string PreparedFaceNotice();

}  // namespace facecap::face
