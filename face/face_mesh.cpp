#include "face/face_mesh.h"

#include <cstdio>
#include <string>

#include "core/error.h"
#include "core/io/file_util.h"

namespace facecap::face {
namespace {

constexpr std::array<const char*, kFacePartCount> kPartNames{"skin",        "lip_inner", "mouth_cavity", "upper_teeth",
                                                             "lower_teeth", "eye_white", "iris",         "pupil"};

// One OBJ corner ("12", "12/4", "12//3", "12/4/3") → 0-based vertex index.
int CornerIndex(std::string_view corner, int vertex_count, const std::string& source, std::uint64_t line) {
  const std::string_view index_text = corner.substr(0, corner.find('/'));
  std::int64_t index = 0;
  if (!io::ParseInt64(index_text, index) || index == 0)
    throw FormatError::AtLine(source, line, "a face corner with a vertex index (1-based, or negative), found \"" +
                                                std::string(corner) + "\"");
  const std::int64_t resolved = index > 0 ? index - 1 : vertex_count + index;
  if (resolved < 0 || resolved >= vertex_count)
    throw FormatError::AtLine(source, line, "a vertex index within the " + std::to_string(vertex_count) +
                                                " vertices defined so far, found " + std::to_string(index));
  return static_cast<int>(resolved);
}

}  // namespace

const char* ToString(FacePart part) { return kPartNames[static_cast<std::size_t>(part)]; }

bool FacePartFromString(std::string_view name, FacePart& part) {
  for (int i = 0; i < kFacePartCount; ++i)
    if (name == kPartNames[static_cast<std::size_t>(i)]) {
      part = static_cast<FacePart>(i);
      return true;
    }
  return false;
}

FaceMesh ParseObj(std::string_view text, const std::string& source_name) {
  FaceMesh mesh;
  FacePart part = FacePart::kSkin;
  io::LineReader lines(io::StripUtf8Bom(text));
  std::string_view line;
  std::vector<std::string_view> fields;
  while (lines.Next(line)) {
    const std::uint64_t number = lines.line_number();
    io::SplitWhitespaceInto(line, fields);
    if (fields.empty() || fields[0].front() == '#') continue;
    const std::string_view keyword = fields[0];
    if (keyword == "v") {
      if (fields.size() < 4) throw FormatError::AtLine(source_name, number, "a vertex \"v x y z\"");
      Eigen::Vector3d position;
      for (int axis = 0; axis < 3; ++axis) {
        if (!io::ParseDouble(fields[static_cast<std::size_t>(axis) + 1], position[axis]) ||
            !std::isfinite(position[axis]))
          throw FormatError::AtLine(source_name, number, "a finite vertex coordinate, found \"" +
                                                             std::string(fields[static_cast<std::size_t>(axis) + 1]) + "\"");
      }
      mesh.vertices.push_back(position);
    } else if (keyword == "f") {
      if (fields.size() < 4)
        throw FormatError::AtLine(source_name, number, "a face with at least 3 corners");
      const int count = mesh.vertex_count();
      const int first = CornerIndex(fields[1], count, source_name, number);
      int previous = CornerIndex(fields[2], count, source_name, number);
      for (std::size_t k = 3; k < fields.size(); ++k) {
        const int next = CornerIndex(fields[k], count, source_name, number);
        mesh.AddTriangle(first, previous, next, part);
        previous = next;
      }
    } else if (keyword == "usemtl") {
      const std::string name = fields.size() > 1 ? std::string(fields[1]) : std::string();
      if (!FacePartFromString(name, part)) {
        std::string known;
        for (const char* part_name : kPartNames) known += std::string(known.empty() ? "" : ", ") + part_name;
        throw FormatError::AtLine(source_name, number, "a face part (" + known + "), found \"" + name + "\"");
      }
    }
  }
  return mesh;
}

FaceMesh ReadObj(const std::filesystem::path& path) { return ParseObj(io::ReadFileBytes(path), path.string()); }

std::string ObjText(const FaceMesh& mesh, const std::string& header) {
  std::string text;
  text.reserve(static_cast<std::size_t>(mesh.vertex_count()) * 36 + static_cast<std::size_t>(mesh.triangle_count()) * 24);
  io::LineReader header_lines(header);
  std::string_view line;
  while (header_lines.Next(line)) text.append("# ").append(line).append("\n");
  text.append("o face\n");
  char buffer[128];
  for (const Eigen::Vector3d& v : mesh.vertices) {
    // Rounded to 0.1 µm; the preparation rounds positions the same way first, so what is written
    // is exactly what was computed and reading back gives the same doubles.
    std::snprintf(buffer, sizeof(buffer), "v %.4f %.4f %.4f\n", v.x(), v.y(), v.z());
    text.append(buffer);
  }
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    const auto ti = static_cast<std::size_t>(t);
    if (t == 0 || mesh.parts[ti] != mesh.parts[ti - 1]) text.append("usemtl ").append(ToString(mesh.parts[ti])).append("\n");
    const auto& tri = mesh.triangles[ti];
    std::snprintf(buffer, sizeof(buffer), "f %d %d %d\n", tri[0] + 1, tri[1] + 1, tri[2] + 1);
    text.append(buffer);
  }
  return text;
}

}  // namespace facecap::face
