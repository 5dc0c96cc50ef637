// facecap face prepare SRC.obj --out DIR: MediaPipe's canonical face mesh → a rigged talking-head
// face (face.obj, rig.json, NOTICE, LICENSE). The shipped data/faces/mediapipe is this command's
// output for the mesh in data/faces/mediapipe_source/ (docs/face-model.md).
#include <cstdio>
#include <memory>

#include "apps/facecap/cli_common.h"
#include "core/error.h"
#include "core/io/output_paths.h"
#include "face/face_prepare.h"

namespace facecap::cli {

void AddFaceCommands(CLI::App& app) {
  auto* face = app.add_subcommand("face", "Talking-head faces: prepare a mesh for FAP animation");
  face->require_subcommand(1);
  auto* prepare = face->add_subcommand("prepare", "Cut, subdivide, add mouth, teeth and eyes, and rig a canonical face mesh");
  struct Args {
    std::string source, out, license;
    bool force = false;
  };
  auto args = std::make_shared<Args>();
  prepare->add_option("SRC", args->source, "MediaPipe's canonical_face_model.obj (468 vertices, cm)")
      ->required()
      ->check(CLI::ExistingFile);
  prepare->add_option("--out", args->out, "Folder for face.obj, rig.json, NOTICE and LICENSE")->required();
  prepare->add_option("--license", args->license, "The source's licence file (default: LICENSE beside SRC)");
  AddForceFlag(prepare, args->force);
  prepare->callback([args] {
    const std::filesystem::path source = args->source;
    const std::filesystem::path license = args->license.empty() ? source.parent_path() / "LICENSE" : std::filesystem::path(args->license);
    if (!std::filesystem::is_regular_file(license))
      throw IoError("no licence file at " + license.string() + ": the face is Apache-2.0 and ships with it (give --license FILE)");
    io::CheckOutputFolder(args->out, {"--out", {source, license}, args->force});
    const face::PreparedFace prepared = face::PrepareFace(face::ReadObj(source), source.string());
    face::WritePreparedFace(prepared, args->out, license);
    int skinned = 0;
    for (const auto& fap : prepared.rig.faps) skinned += fap.kind == face::FapKind::kSkin ? 1 : 0;
    std::printf("%s → %s: %d vertices, %d triangles, %zu FAPs (%d skinned), FAPU mm: IRISD0 %.3f ES0 %.3f ENS0 %.3f "
                "MNS0 %.3f MW0 %.3f\n",
                source.c_str(), args->out.c_str(), prepared.mesh.vertex_count(), prepared.mesh.triangle_count(),
                prepared.rig.faps.size(), skinned, prepared.rig.fapu.irisd0, prepared.rig.fapu.es0, prepared.rig.fapu.ens0,
                prepared.rig.fapu.mns0, prepared.rig.fapu.mw0);
  });
}

}  // namespace facecap::cli
