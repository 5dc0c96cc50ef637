#include "face/face_rig.h"

#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/json_fields.h"
#include "core/io/json_text.h"
#include "core/mpeg4/fap_table.h"

namespace facecap::face {
namespace {

constexpr const char* kFormat = "facecap-face-rig";
constexpr const char* kDocument = "face rig";

FapKind KindForFap(int id) {
  if (id == 3 || id == 14 || id == 15) return FapKind::kJaw;
  if (id >= 23 && id <= 28) return FapKind::kEyeball;
  if (id >= 48 && id <= 50) return FapKind::kHead;
  return FapKind::kSkin;
}

// A field whose type is right but whose value is not.
[[noreturn]] void Bad(const std::string& source, const std::string& field, const std::string& expected,
                      const std::string& found) {
  throw FormatError(source, {}, std::string(kDocument) + " field \"" + field + "\": " + expected + ", found " + found);
}

std::string Join(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

class Reader {
 public:
  Reader(std::string source, int vertex_count) : source_(std::move(source)), vertex_count_(vertex_count) {}

  double Positive(const io::JsonFields& fields, const std::string& path, std::string_view key, double max) const {
    const double value = fields.RequiredNumber(key, "a number");
    if (!(value > 0.0 && value <= max))
      Bad(source_, Join(path, key), "a number > 0 and <= " + io::FormatDouble(max), io::FormatDouble(value));
    return value;
  }
  double Finite(const io::JsonFields& fields, const std::string& path, std::string_view key) const {
    const double value = fields.RequiredNumber(key, "a number");
    if (!std::isfinite(value) || std::abs(value) > 1e6)
      Bad(source_, Join(path, key), "a finite number of mm (|x| <= 1e6)", io::FormatDouble(value));
    return value;
  }
  Eigen::Vector3d Vector(const io::JsonFields& fields, const std::string& path, std::string_view key) const {
    const nlohmann::json& array = fields.RequiredArray(key, "an array of 3 numbers");
    if (array.size() != 3) Bad(source_, Join(path, key), "an array of 3 numbers", std::to_string(array.size()) + " elements");
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) {
      const nlohmann::json& element = array[static_cast<std::size_t>(k)];
      if (!element.is_number()) fields.Fail(std::string(key) + "[" + std::to_string(k) + "]", "a number", &element);
      v[k] = element.get<double>();
      if (!std::isfinite(v[k]) || std::abs(v[k]) > 1e6)
        Bad(source_, Join(path, key) + "[" + std::to_string(k) + "]", "a finite number (|x| <= 1e6)", io::FormatDouble(v[k]));
    }
    return v;
  }
  int Vertex(const nlohmann::json& value, const std::string& field) const {
    if (!value.is_number_integer()) Bad(source_, field, "a vertex index (an integer)", io::JsonTypeName(value));
    const std::int64_t index = value.get<std::int64_t>();
    if (index < 0 || index >= vertex_count_)
      Bad(source_, field, "a vertex index 0.." + std::to_string(vertex_count_ - 1) + " of the mesh", std::to_string(index));
    return static_cast<int>(index);
  }
  std::vector<int> VertexList(const io::JsonFields& fields, const std::string& path, std::string_view key) const {
    const nlohmann::json& array = fields.RequiredArray(key, "an array of vertex indices");
    if (array.size() < 2) Bad(source_, Join(path, key), "at least 2 vertex indices", std::to_string(array.size()));
    std::vector<int> list;
    for (std::size_t i = 0; i < array.size(); ++i)
      list.push_back(Vertex(array[i], Join(path, key) + "[" + std::to_string(i) + "]"));
    return list;
  }
  VertexRange Range(const io::JsonFields& fields, const std::string& path) const {
    VertexRange range;
    const std::int64_t first = fields.RequiredInteger("first_vertex");
    const std::int64_t count = fields.RequiredInteger("vertex_count");
    if (first < 0 || first > vertex_count_)
      Bad(source_, Join(path, "first_vertex"), "0.." + std::to_string(vertex_count_), std::to_string(first));
    if (count < 0 || first + count > vertex_count_)
      Bad(source_, Join(path, "vertex_count"),
          "a count that keeps the range inside the mesh's " + std::to_string(vertex_count_) + " vertices",
          std::to_string(count));
    range.first = static_cast<int>(first);
    range.count = static_cast<int>(count);
    return range;
  }
  const std::string& source() const { return source_; }

 private:
  std::string source_;
  int vertex_count_;
};

nlohmann::ordered_json VectorJson(const Eigen::Vector3d& v) { return nlohmann::ordered_json::array({v.x(), v.y(), v.z()}); }

nlohmann::ordered_json RangeJson(const VertexRange& range) {
  return {{"first_vertex", range.first}, {"vertex_count", range.count}};
}

}  // namespace

const char* ToString(FapKind kind) {
  switch (kind) {
    case FapKind::kSkin: return "skin";
    case FapKind::kJaw: return "jaw";
    case FapKind::kEyeball: return "eyeball";
    case FapKind::kHead: return "head";
  }
  return "?";
}

int FaceRig::FeaturePointVertex(std::string_view id) const {
  for (const auto& point : feature_points)
    if (point.id == id) return point.vertex;
  return -1;
}

const RigFap* FaceRig::FindFap(int id) const {
  for (const auto& fap : faps)
    if (fap.id == id) return &fap;
  return nullptr;
}

namespace {

// `driven_points` (optional): each point a skin vertex that no FAP reads along the axis, each term
// a supported skin or jaw FAP; shares bounded so a typo cannot fling the skin.
void ReadDrivenPoints(const io::JsonFields& root, const Reader& read, FaceRig& rig) {
  const std::string& source = read.source();
  root.ForEachObject("driven_points", [&](const io::JsonFields& fields) {
    const std::string path = "driven_points[" + std::to_string(rig.driven_points.size()) + "]";
    RigDrivenPoint point;
    point.point = fields.RequiredString("point", "a feature point id");
    if (rig.FeaturePointVertex(point.point) < 0)
      Bad(source, path + ".point", "a feature point id with a vertex", "\"" + point.point + "\"");
    const std::string axis = fields.RequiredString("axis", "\"x\", \"y\" or \"z\"");
    if (axis.size() != 1 || std::string_view("xyz").find(axis[0]) == std::string_view::npos)
      Bad(source, path + ".axis", "\"x\", \"y\" or \"z\"", "\"" + axis + "\"");
    point.axis = static_cast<int>(std::string_view("xyz").find(axis[0]));
    for (const RigFap& fap : rig.faps) {
      const core::FapDefinition* definition = core::FindFap(fap.id);
      if ((fap.kind == FapKind::kSkin || fap.kind == FapKind::kJaw) && definition->feature_point == point.point &&
          std::abs(definition->direction[point.axis]) > 0.5)
        Bad(source, path + ".axis", "an axis no FAP reads at " + point.point,
            "\"" + axis + "\" (FAP " + std::to_string(fap.id) + " reads it)");
    }
    for (const RigDrivenPoint& other : rig.driven_points)
      if (other.point == point.point && other.axis == point.axis)
        Bad(source, path + ".point", "each point and axis driven once", "\"" + point.point + "\" " + axis + " again");
    const std::string unit = fields.RequiredString("unit", "\"MNS\", \"MW\", \"ENS\", \"ES\" or \"IRISD\"");
    bool known = false;
    for (const core::FapUnit candidate : {core::FapUnit::kMNS, core::FapUnit::kMW, core::FapUnit::kENS, core::FapUnit::kES, core::FapUnit::kIRISD})
      if (unit == core::ToString(candidate)) point.unit = candidate, known = true;
    if (!known) Bad(source, path + ".unit", "\"MNS\", \"MW\", \"ENS\", \"ES\" or \"IRISD\"", "\"" + unit + "\"");
    point.radius_mm = read.Positive(fields, path, "radius_mm", 200);
    const nlohmann::json& terms = fields.RequiredArray("terms", "an array of {fap, share}");
    for (std::size_t k = 0; k < terms.size(); ++k) {
      const io::JsonFields term = fields.Element("terms", k, terms);
      const std::string term_path = path + ".terms[" + std::to_string(k) + "]";
      const std::int64_t id = term.RequiredInteger("fap", "a supported skin or jaw FAP");
      const RigFap* fap = rig.FindFap(static_cast<int>(id));
      if (!fap || (fap->kind != FapKind::kSkin && fap->kind != FapKind::kJaw))
        Bad(source, term_path + ".fap", "a supported skin or jaw FAP of this rig", std::to_string(id));
      const double share = term.RequiredNumber("share");
      if (!(std::abs(share) <= 2.0)) Bad(source, term_path + ".share", "a number in [-2, 2]", io::FormatDouble(share));
      point.terms.push_back({fap->id, share});
    }
    point.rule = fields.String("rule");
    rig.driven_points.push_back(std::move(point));
  });
}

}  // namespace

std::string RigToJson(const FaceRig& rig) {
  nlohmann::ordered_json json;
  json["format"] = kFormat;
  json["version"] = 1;
  json["name"] = rig.name;
  json["description"] = rig.description;
  json["mesh"] = rig.mesh_file;
  json["frame"] = "MPEG-4 head frame, millimetres: +x toward the face's left, +y up, +z forward";
  json["fapu"] = {{"irisd0_mm", rig.fapu.irisd0},
                  {"es0_mm", rig.fapu.es0},
                  {"ens0_mm", rig.fapu.ens0},
                  {"mns0_mm", rig.fapu.mns0},
                  {"mw0_mm", rig.fapu.mw0}};
  auto& points = json["feature_points"] = nlohmann::ordered_json::array();
  for (const auto& point : rig.feature_points) {
    nlohmann::ordered_json entry{{"id", point.id}};
    entry["vertex"] = point.vertex >= 0 ? nlohmann::ordered_json(point.vertex) : nlohmann::ordered_json(nullptr);
    entry["rule"] = point.rule;
    points.push_back(entry);
  }
  auto& faps = json["faps"] = nlohmann::ordered_json::array();
  for (const auto& fap : rig.faps) {
    const core::FapDefinition* definition = core::FindFap(fap.id);
    nlohmann::ordered_json entry{{"id", fap.id}, {"name", definition ? std::string(definition->name) : ""},
                                 {"kind", ToString(fap.kind)}};
    if (fap.kind == FapKind::kSkin) {
      entry["radius_mm"] = fap.radius_mm;
      entry["slides"] = fap.slides;
      if (fap.depth_per_mm != 0.0) entry["depth_per_mm"] = fap.depth_per_mm;
      if (!fap.held_at.empty()) entry["held_at"] = fap.held_at;
      if (fap.depth_per_jaw_mm != 0.0) entry["depth_per_jaw_mm"] = fap.depth_per_jaw_mm;
      if (!fap.plateau_to.empty()) entry["plateau_to"] = fap.plateau_to;
    }
    faps.push_back(entry);
  }
  auto& unsupported = json["unsupported_faps"] = nlohmann::ordered_json::array();
  for (const auto& fap : rig.unsupported) unsupported.push_back({{"id", fap.id}, {"reason", fap.reason}});
  for (const auto& [name, eye] : {std::pair{"left", &rig.left_eye}, std::pair{"right", &rig.right_eye}}) {
    nlohmann::ordered_json entry = RangeJson(eye->vertices);
    entry["centre_mm"] = VectorJson(eye->centre_mm);
    json["eyes"][name] = entry;
  }
  const RigJaw& jaw = rig.jaw;
  json["jaw"] = {{"pivot_mm", VectorJson(jaw.pivot_mm)},
                 {"axis", VectorJson(jaw.axis)},
                 {"rotation_radius_mm", jaw.rotation_radius_mm},
                 {"glide_anchor", jaw.glide_anchor},
                 {"upper_lip_contour", jaw.upper_lip_contour},
                 {"lower_lip_contour", jaw.lower_lip_contour},
                 {"upper_lip_outer_contour", jaw.upper_lip_outer_contour},
                 {"lower_lip_outer_contour", jaw.lower_lip_outer_contour},
                 {"corner_ramp", jaw.corner_ramp},
                 {"fixed_above_y_mm", jaw.fixed_above_y_mm},
                 {"rigid_below_y_mm", jaw.rigid_below_y_mm},
                 {"followers", jaw.followers},
                 {"chin_radius_mm", jaw.chin_radius_mm},
                 {"lower_teeth", RangeJson(jaw.lower_teeth)},
                 {"cavity", RangeJson(jaw.cavity)},
                 {"cavity_hinge_y_mm", jaw.cavity_hinge_y_mm},
                 {"cavity_blend_mm", jaw.cavity_blend_mm}};
  json["head"] = {{"pivot_mm", VectorJson(rig.head_pivot_mm)}};
  json["skinning"] = {{"cutoff_radii", rig.skinning.cutoff_radii},
                      {"hole_fraction", rig.skinning.hole_fraction},
                      {"share_within", rig.skinning.share_within},
                      {"slide_max_slope", rig.skinning.slide_max_slope}};
  if (!rig.driven_points.empty()) {
    auto& driven = json["driven_points"] = nlohmann::ordered_json::array();
    for (const RigDrivenPoint& point : rig.driven_points) {
      nlohmann::ordered_json entry{{"point", point.point},
                                   {"axis", std::string(1, "xyz"[point.axis])},
                                   {"unit", core::ToString(point.unit)},
                                   {"radius_mm", point.radius_mm}};
      auto& terms = entry["terms"] = nlohmann::ordered_json::array();
      for (const RigDrivenTerm& term : point.terms) terms.push_back({{"fap", term.fap}, {"share", term.share}});
      entry["rule"] = point.rule;
      driven.push_back(entry);
    }
  }
  return json.dump(2) + "\n";
}

FaceRig RigFromJson(std::string_view text, const std::string& source_name, int vertex_count) {
  const nlohmann::json json = io::ParseJson(text, source_name);
  const io::JsonFields root(json, source_name, kDocument);
  const Reader read(source_name, vertex_count);
  if (root.RequiredString("format", "\"facecap-face-rig\"") != kFormat)
    Bad(source_name, "format", "\"facecap-face-rig\"", "\"" + root.String("format") + "\"");
  const std::int64_t version = root.RequiredInteger("version");
  if (version != 1) Bad(source_name, "version", "1 (the only version this facecap reads)", std::to_string(version));

  FaceRig rig;
  rig.name = root.String("name");
  rig.description = root.String("description");
  rig.mesh_file = root.String("mesh", "face.obj");
  if (rig.mesh_file.empty() || rig.mesh_file.find('/') != std::string::npos || rig.mesh_file == "." || rig.mesh_file == "..")
    Bad(source_name, "mesh", "a file name beside the rig (no folders)", "\"" + rig.mesh_file + "\"");

  if (!root.Given("fapu")) root.Fail("fapu", "an object with the face's FAPU");
  const io::JsonFields fapu(*root.Given("fapu"), source_name, kDocument, "fapu");
  rig.fapu.irisd0 = read.Positive(fapu, "fapu", "irisd0_mm", 1000);
  rig.fapu.es0 = read.Positive(fapu, "fapu", "es0_mm", 1000);
  rig.fapu.ens0 = read.Positive(fapu, "fapu", "ens0_mm", 1000);
  rig.fapu.mns0 = read.Positive(fapu, "fapu", "mns0_mm", 1000);
  rig.fapu.mw0 = read.Positive(fapu, "fapu", "mw0_mm", 1000);

  std::set<std::string> point_ids;
  root.RequiredArray("feature_points", "an array of feature points");
  root.ForEachObject("feature_points", [&](const io::JsonFields& fields) {
    RigFeaturePoint point;
    point.id = fields.RequiredString("id", "a feature point id such as \"2.1\"");
    const std::size_t dot = point.id.find('.');
    std::int64_t group = 0, index = 0;
    if (dot == std::string::npos || !io::ParseInt64(point.id.substr(0, dot), group) ||
        !io::ParseInt64(point.id.substr(dot + 1), index) || group < 2 || group > 11 || index < 1 || index > 20)
      Bad(source_name, "feature_points[" + std::to_string(rig.feature_points.size()) + "].id",
          "an MPEG-4 feature point id \"G.N\" with G in 2..11", "\"" + point.id + "\"");
    if (!point_ids.insert(point.id).second)
      Bad(source_name, "feature_points[" + std::to_string(rig.feature_points.size()) + "].id", "ids listed once",
          "\"" + point.id + "\" again");
    const nlohmann::json* vertex = fields.Find("vertex");
    if (vertex && !vertex->is_null())
      point.vertex = read.Vertex(*vertex, "feature_points[" + std::to_string(rig.feature_points.size()) + "].vertex");
    point.rule = fields.String("rule");
    rig.feature_points.push_back(std::move(point));
  });

  std::set<int> fap_ids;
  root.RequiredArray("faps", "an array of the supported FAPs");
  root.ForEachObject("faps", [&](const io::JsonFields& fields) {
    const std::string path = "faps[" + std::to_string(rig.faps.size()) + "]";
    RigFap fap;
    const std::int64_t id = fields.RequiredInteger("id", "a FAP number 3..68");
    const core::FapDefinition* definition = core::FindFap(static_cast<int>(id));
    if (!definition) Bad(source_name, path + ".id", "a FAP number 3..68", std::to_string(id));
    fap.id = static_cast<int>(id);
    if (!fap_ids.insert(fap.id).second) Bad(source_name, path + ".id", "each FAP listed once", std::to_string(id) + " again");
    const std::string kind = fields.RequiredString("kind", "\"skin\", \"jaw\", \"eyeball\" or \"head\"");
    fap.kind = KindForFap(fap.id);
    if (kind != ToString(fap.kind))
      Bad(source_name, path + ".kind", std::string("\"") + ToString(fap.kind) + "\" for FAP " + std::to_string(id),
          "\"" + kind + "\"");
    if (fap.kind == FapKind::kSkin) {
      if (definition->direction.isZero())
        Bad(source_name, path + ".id", "a FAP with an MPEG-4 direction (skinning moves a point along it)",
            std::to_string(id) + " (" + std::string(definition->name) + ")");
      fap.radius_mm = read.Positive(fields, path, "radius_mm", 200);
      if (const nlohmann::json* slides = fields.Find("slides")) {
        if (!slides->is_boolean()) Bad(source_name, path + ".slides", "true or false", io::JsonTypeName(*slides));
        fap.slides = slides->get<bool>();
        if (fap.slides && std::abs(definition->direction.z()) > 0.5)
          Bad(source_name, path + ".slides", "false for a FAP that moves along depth (the slide adds depth)", "true");
      }
      if (const nlohmann::json* depth = fields.Find("depth_per_mm")) {
        if (!depth->is_number() || !(std::abs(depth->get<double>()) <= 2.0))
          Bad(source_name, path + ".depth_per_mm", "a number in [-2, 2]",
              depth->is_number() ? depth->dump() : io::JsonTypeName(*depth));
        fap.depth_per_mm = depth->get<double>();
        if (fap.depth_per_mm != 0.0 && (fap.slides || std::abs(definition->direction.z()) > 0.5))
          Bad(source_name, path + ".depth_per_mm", "0 for a FAP that slides or moves along depth", depth->dump());
      }
      if (const nlohmann::json* depth = fields.Find("depth_per_jaw_mm")) {
        if (!depth->is_number() || !(std::abs(depth->get<double>()) <= 1.0))
          Bad(source_name, path + ".depth_per_jaw_mm", "a number in [-1, 1]",
              depth->is_number() ? depth->dump() : io::JsonTypeName(*depth));
        fap.depth_per_jaw_mm = depth->get<double>();
        if (fap.depth_per_jaw_mm != 0.0 && std::abs(definition->direction.z()) > 0.5)
          Bad(source_name, path + ".depth_per_jaw_mm", "0 for a FAP that moves along depth", depth->dump());
      }
      if (const nlohmann::json* held = fields.Find("held_at")) {
        if (!held->is_array()) Bad(source_name, path + ".held_at", "an array of feature point ids", io::JsonTypeName(*held));
        for (std::size_t k = 0; k < held->size(); ++k) {
          const nlohmann::json& point = (*held)[k];
          if (!point.is_string() || rig.FeaturePointVertex(point.get<std::string>()) < 0 ||
              point.get<std::string>() == definition->feature_point)
            Bad(source_name, path + ".held_at[" + std::to_string(k) + "]", "a feature point id with a vertex, not the FAP's own",
                point.is_string() ? "\"" + point.get<std::string>() + "\"" : io::JsonTypeName(point));
          fap.held_at.push_back(point.get<std::string>());
        }
      }
      if (const nlohmann::json* plateau = fields.Find("plateau_to")) {
        if (!plateau->is_string() || rig.FeaturePointVertex(plateau->get<std::string>()) < 0)
          Bad(source_name, path + ".plateau_to", "a feature point id with a vertex",
              plateau->is_string() ? "\"" + plateau->get<std::string>() + "\"" : io::JsonTypeName(*plateau));
        fap.plateau_to = plateau->get<std::string>();
      }
    }
    if (fap.kind != FapKind::kHead && rig.FeaturePointVertex(definition->feature_point) < 0 && fap.kind != FapKind::kEyeball)
      Bad(source_name, path + ".id",
          "a FAP whose feature point has a vertex (FAP " + std::to_string(id) + " moves " +
              std::string(definition->feature_point) + ")",
          "no vertex for " + std::string(definition->feature_point));
    if (!rig.faps.empty() && rig.faps.back().id > fap.id)
      Bad(source_name, path + ".id", "FAPs in ascending order", std::to_string(id) + " after " + std::to_string(rig.faps.back().id));
    rig.faps.push_back(fap);
  });
  root.ForEachObject("unsupported_faps", [&](const io::JsonFields& fields) {
    rig.unsupported.push_back({static_cast<int>(fields.RequiredInteger("id")), fields.String("reason")});
  });

  if (!root.Given("eyes")) root.Fail("eyes", "an object with \"left\" and \"right\" eyeballs");
  const io::JsonFields eyes(*root.Given("eyes"), source_name, kDocument, "eyes");
  for (const auto& [name, eye] : {std::pair{"left", &rig.left_eye}, std::pair{"right", &rig.right_eye}}) {
    if (!eyes.Given(name)) eyes.Fail(name, "an object");
    const io::JsonFields fields(*eyes.Given(name), source_name, kDocument, std::string("eyes.") + name);
    eye->vertices = read.Range(fields, std::string("eyes.") + name);
    eye->centre_mm = read.Vector(fields, std::string("eyes.") + name, "centre_mm");
  }
  for (const RigFap& fap : rig.faps)
    if (fap.kind == FapKind::kEyeball && (rig.left_eye.vertices.count == 0 || rig.right_eye.vertices.count == 0))
      Bad(source_name, "eyes", "eyeball vertices for the eyeball FAPs", "an empty eye");

  if (!root.Given("jaw")) root.Fail("jaw", "an object");
  const io::JsonFields jaw(*root.Given("jaw"), source_name, kDocument, "jaw");
  RigJaw& j = rig.jaw;
  j.pivot_mm = read.Vector(jaw, "jaw", "pivot_mm");
  j.axis = read.Vector(jaw, "jaw", "axis");
  // Kept as written (the deformer normalises it), so a rig reads back to the same text.
  if (j.axis.norm() < 1e-9) Bad(source_name, "jaw.axis", "a direction (not zero)", "[0, 0, 0]");
  j.rotation_radius_mm = read.Positive(jaw, "jaw", "rotation_radius_mm", 1e5);
  j.glide_anchor = jaw.RequiredString("glide_anchor", "a feature point id");
  j.upper_lip_contour = read.VertexList(jaw, "jaw", "upper_lip_contour");
  j.lower_lip_contour = read.VertexList(jaw, "jaw", "lower_lip_contour");
  j.upper_lip_outer_contour = read.VertexList(jaw, "jaw", "upper_lip_outer_contour");
  j.lower_lip_outer_contour = read.VertexList(jaw, "jaw", "lower_lip_outer_contour");
  j.corner_ramp = read.Positive(jaw, "jaw", "corner_ramp", 1.0);
  j.fixed_above_y_mm = read.Finite(jaw, "jaw", "fixed_above_y_mm");
  j.rigid_below_y_mm = read.Finite(jaw, "jaw", "rigid_below_y_mm");
  if (!(j.rigid_below_y_mm < j.fixed_above_y_mm))
    Bad(source_name, "jaw.rigid_below_y_mm", "a height below jaw.fixed_above_y_mm", io::FormatDouble(j.rigid_below_y_mm));
  const nlohmann::json& followers = jaw.RequiredArray("followers", "an array of feature point ids");
  for (std::size_t i = 0; i < followers.size(); ++i) {
    if (!followers[i].is_string() || rig.FeaturePointVertex(followers[i].get<std::string>()) < 0)
      Bad(source_name, "jaw.followers[" + std::to_string(i) + "]", "a feature point id with a vertex",
          followers[i].is_string() ? "\"" + followers[i].get<std::string>() + "\"" : io::JsonTypeName(followers[i]));
    j.followers.push_back(followers[i].get<std::string>());
  }
  j.chin_radius_mm = read.Positive(jaw, "jaw", "chin_radius_mm", 200);
  for (const auto& [key, range] : {std::pair{"lower_teeth", &j.lower_teeth}, std::pair{"cavity", &j.cavity}}) {
    if (!jaw.Given(key)) jaw.Fail(key, "an object with first_vertex and vertex_count");
    *range = read.Range(io::JsonFields(*jaw.Given(key), source_name, kDocument, std::string("jaw.") + key),
                        std::string("jaw.") + key);
  }
  j.cavity_hinge_y_mm = read.Finite(jaw, "jaw", "cavity_hinge_y_mm");
  j.cavity_blend_mm = read.Positive(jaw, "jaw", "cavity_blend_mm", 1000);
  const bool has_jaw_fap = rig.FindFap(3) || rig.FindFap(14) || rig.FindFap(15);
  if (has_jaw_fap && rig.FeaturePointVertex(j.glide_anchor) < 0)
    Bad(source_name, "jaw.glide_anchor", "a feature point id with a vertex", "\"" + j.glide_anchor + "\"");

  if (!root.Given("head")) root.Fail("head", "an object with pivot_mm");
  rig.head_pivot_mm = read.Vector(io::JsonFields(*root.Given("head"), source_name, kDocument, "head"), "head", "pivot_mm");
  if (const nlohmann::json* skinning = root.Given("skinning")) {
    const io::JsonFields fields(*skinning, source_name, kDocument, "skinning");
    rig.skinning.cutoff_radii = read.Positive(fields, "skinning", "cutoff_radii", 10);
    rig.skinning.hole_fraction = read.Positive(fields, "skinning", "hole_fraction", 0.9);
    rig.skinning.share_within = read.Positive(fields, "skinning", "share_within", 10);
    if (fields.Find("slide_max_slope")) rig.skinning.slide_max_slope = read.Positive(fields, "skinning", "slide_max_slope", 10);
  }
  ReadDrivenPoints(root, read, rig);
  return rig;
}

FaceRig ReadRig(const std::filesystem::path& path, int vertex_count) {
  return RigFromJson(io::ReadFileBytes(path), path.string(), vertex_count);
}

}  // namespace facecap::face
