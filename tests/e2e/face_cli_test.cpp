// `facecap face prepare` as a user runs it: it makes the shipped face, follows the overwrite rule
// (core/io/output_paths.h) and says what is missing.
#include <gtest/gtest.h>

#include "tests/e2e/e2e_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

const std::filesystem::path kSource = SourceDir() / "data/faces/mediapipe_source/canonical_face_model.obj";

std::pair<int, std::string> Prepare(const std::string& arguments) {
  return RunCommand(Quote(FACECAP_CLI) + " face prepare " + arguments + " 2>&1");
}

TEST(FaceCli, PrepareMakesTheShippedFaceAndKeepsToTheOverwriteRule) {
  TempDir dir;
  const std::filesystem::path out = dir / "face";
  auto [code, output] = Prepare(Quote(kSource) + " --out " + Quote(out));
  ASSERT_EQ(code, 0) << output;
  EXPECT_NE(output.find("16080 triangles"), std::string::npos) << output;
  for (const char* file : {"face.obj", "rig.json", "NOTICE", "LICENSE"})
    EXPECT_TRUE(ReadText(out / file) == ReadText(SourceDir() / "data/faces/mediapipe" / file)) << file;
  // Again without --force: refused before any work, naming the option.
  std::tie(code, output) = Prepare(Quote(kSource) + " --out " + Quote(out));
  EXPECT_EQ(code, 1) << output;
  EXPECT_NE(output.find("--out"), std::string::npos) << output;
  EXPECT_NE(output.find("--force"), std::string::npos) << output;
  std::tie(code, output) = Prepare(Quote(kSource) + " --out " + Quote(out) + " --force");
  EXPECT_EQ(code, 0) << output;
  // Never into the folder that holds the input, even with --force.
  std::tie(code, output) = Prepare(Quote(kSource) + " --out " + Quote(kSource.parent_path()) + " --force");
  EXPECT_EQ(code, 1) << output;
}

TEST(FaceCli, PrepareNeedsTheSourcesLicence) {
  TempDir dir;
  std::filesystem::copy_file(kSource, dir / "canonical_face_model.obj");
  auto [code, output] = Prepare(Quote(dir / "canonical_face_model.obj") + " --out " + Quote(dir / "out"));
  EXPECT_EQ(code, 1) << output;
  EXPECT_NE(output.find("licence"), std::string::npos) << output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  // A file that is not the canonical face is refused with the reason.
  WriteText(dir / "cube.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  WriteText(dir / "LICENSE", "licence text\n");
  std::tie(code, output) = Prepare(Quote(dir / "cube.obj") + " --out " + Quote(dir / "out2"));
  EXPECT_EQ(code, 1) << output;
  EXPECT_NE(output.find("468"), std::string::npos) << output;
}

}  // namespace
}  // namespace facecap::test
