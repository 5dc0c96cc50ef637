#include "core/mpeg4/fap_map.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <Eigen/QR>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/json_text.h"
#include "core/memory.h"

namespace facecap::core {
namespace {

constexpr int kFormatVersion = 1;
constexpr const char* kFormatName = "facecap-fap-map";

int FapCount() { return static_cast<int>(MarkerFaps().size()); }

}  // namespace

FapMap::FapMap(std::vector<std::string> marker_names, Eigen::MatrixXd m, Eigen::VectorXd x0, Eigen::VectorXd f0,
               Fapu fapu, std::string layout_name)
    : fap_ids_(MarkerFapIds()),
      marker_names_(std::move(marker_names)),
      layout_name_(std::move(layout_name)),
      m_(std::move(m)),
      fapu_(fapu) {
  const Eigen::Index columns = 3 * static_cast<Eigen::Index>(marker_names_.size());
  if (m_.rows() != FapCount() || m_.cols() != columns)
    throw Error("FapMap: m is " + std::to_string(m_.rows()) + " × " + std::to_string(m_.cols()) + ", expected " +
                std::to_string(FapCount()) + " × " + std::to_string(columns) + " (38 FAPs × 3 per marker)");
  if (!m_.allFinite()) throw Error("FapMap: m has non-finite weights");
  fapu_.Check();
  set_x0(x0);
  set_f0(f0);

  unit_mm_.resize(FapCount());
  for (int r = 0; r < FapCount(); ++r) unit_mm_[r] = fapu_.UnitMm(MarkerFaps()[static_cast<std::size_t>(r)].unit);

  terms_.assign(static_cast<std::size_t>(FapCount()), {});
  for (int r = 0; r < FapCount(); ++r)
    for (Eigen::Index c = 0; c < columns; ++c)
      if (m_(r, c) != 0.0) terms_[static_cast<std::size_t>(r)].push_back({static_cast<int>(c), m_(r, c)});

  // Computed once: the map is fixed for a session while ToMarkers runs per frame.
  const Eigen::MatrixXd scaled = unit_mm_.cwiseInverse().asDiagonal() * m_;
  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> decomposition(scaled);
  pseudo_inverse_ = decomposition.pseudoInverse();
  rank_ = static_cast<int>(decomposition.rank());
}

void FapMap::set_x0(const Eigen::VectorXd& x0) {
  if (x0.size() != 3 * marker_count())
    throw Error("FapMap: x0 has " + std::to_string(x0.size()) + " entries, expected " +
                std::to_string(3 * marker_count()) + " (x y z per facial marker)");
  if (!x0.allFinite()) throw Error("FapMap: x0 (neutral face) has non-finite coordinates");
  x0_ = x0;
}

void FapMap::set_f0(const Eigen::VectorXd& f0) {
  if (f0.size() != FapCount())
    throw Error("FapMap: f0 has " + std::to_string(f0.size()) + " entries, expected " + std::to_string(FapCount()));
  if (!f0.allFinite()) throw Error("FapMap: f0 has non-finite values");
  f0_ = f0;
}

Eigen::VectorXd FapMap::ToFaps(const Eigen::Ref<const Eigen::VectorXd>& x_head_mm) const {
  if (x_head_mm.size() != x0_.size())
    throw Error("FapMap::ToFaps: got " + std::to_string(x_head_mm.size()) + " coordinates, expected " +
                std::to_string(x0_.size()));
  Eigen::VectorXd faps(FapCount());
  for (int r = 0; r < FapCount(); ++r) {
    double displacement_mm = 0.0;
    for (const Term& term : terms_[static_cast<std::size_t>(r)])
      displacement_mm += term.weight * (x_head_mm[term.column] - x0_[term.column]);
    faps[r] = displacement_mm / unit_mm_[r] + f0_[r];
  }
  return faps;
}

Eigen::MatrixXd FapMap::ToFapFrames(const Eigen::Ref<const Eigen::MatrixXd>& x_head_mm) const {
  if (x_head_mm.cols() != x0_.size())
    throw Error("FapMap::ToFapFrames: got " + std::to_string(x_head_mm.cols()) + " columns, expected " +
                std::to_string(x0_.size()));
  Eigen::MatrixXd faps(x_head_mm.rows(), FapCount());
  for (Eigen::Index frame = 0; frame < x_head_mm.rows(); ++frame)
    faps.row(frame) = ToFaps(x_head_mm.row(frame).transpose()).transpose();
  return faps;
}

Eigen::VectorXd FapMap::ToMarkers(const Eigen::Ref<const Eigen::VectorXd>& faps) const {
  if (faps.size() != FapCount())
    throw Error("FapMap::ToMarkers: got " + std::to_string(faps.size()) + " FAPs, expected " +
                std::to_string(FapCount()));
  return x0_ + pseudo_inverse_ * (faps - f0_);
}

Eigen::MatrixXd FapMap::ToMarkerFrames(const Eigen::Ref<const Eigen::MatrixXd>& faps) const {
  if (faps.cols() != FapCount())
    throw Error("FapMap::ToMarkerFrames: got " + std::to_string(faps.cols()) + " columns, expected " +
                std::to_string(FapCount()));
  Eigen::MatrixXd markers = (faps.rowwise() - f0_.transpose()) * pseudo_inverse_.transpose();
  markers.rowwise() += x0_.transpose();
  return markers;
}

void FapMap::ToMarkerFrames(const Eigen::Ref<const Eigen::MatrixXd>& faps, PointMatrix& markers) const {
  if (faps.cols() != FapCount())
    throw Error("FapMap::ToMarkerFrames: got " + std::to_string(faps.cols()) + " columns, expected " +
                std::to_string(FapCount()));
  markers.resize(faps.rows(), pseudo_inverse_.rows());
  AdviseHugePagesFor(markers);
  constexpr Eigen::Index kBlock = 2048;  // 2048 × 87 doubles: stays in cache
  // Row-major like the Take, so the float copy runs along memory.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> block;
  for (Eigen::Index first = 0; first < faps.rows(); first += kBlock) {
    const Eigen::Index rows = std::min(kBlock, faps.rows() - first);
    block.noalias() = (faps.middleRows(first, rows).rowwise() - f0_.transpose()) * pseudo_inverse_.transpose();
    block.rowwise() += x0_.transpose();
    markers.middleRows(first, rows) = block.cast<float>();
  }
}

void FapMap::ToMarkerFramesFromScores(const Eigen::Ref<const Eigen::MatrixXd>& scores,
                                      const Eigen::Ref<const Eigen::MatrixXd>& components,
                                      const Eigen::Ref<const Eigen::VectorXd>& mean, PointMatrix& markers) const {
  if (components.cols() != FapCount() || mean.size() != FapCount() || scores.cols() != components.rows())
    throw Error("FapMap::ToMarkerFramesFromScores: scores " + std::to_string(scores.cols()) + " columns, components " +
                std::to_string(components.rows()) + " × " + std::to_string(components.cols()) + ", mean " +
                std::to_string(mean.size()) + "; expected K columns, K × " + std::to_string(FapCount()) + " and " +
                std::to_string(FapCount()));
  // markers = (scores·C + 1·meanᵀ − 1·f0ᵀ)·P⁺ᵀ + 1·x0ᵀ = scores·(C·P⁺ᵀ) + 1·((mean − f0)ᵀ·P⁺ᵀ + x0ᵀ).
  const Eigen::MatrixXf folded = (components * pseudo_inverse_.transpose()).cast<float>();
  const Eigen::RowVectorXf offset =
      ((mean - f0_).transpose() * pseudo_inverse_.transpose() + x0_.transpose()).cast<float>();
  markers.resize(scores.rows(), pseudo_inverse_.rows());
  AdviseHugePagesFor(markers);
  constexpr Eigen::Index kBlock = 4096;  // 4096 × K floats of scores: stays in cache
  Eigen::MatrixXf block;
  for (Eigen::Index first = 0; first < scores.rows(); first += kBlock) {
    const Eigen::Index rows = std::min(kBlock, scores.rows() - first);
    block = scores.middleRows(first, rows).cast<float>();
    markers.middleRows(first, rows).noalias() = block * folded;
    markers.middleRows(first, rows).rowwise() += offset;
  }
}

Eigen::VectorXd FapMap::ProjectFaps(const Eigen::Ref<const Eigen::VectorXd>& faps) const {
  return ToFaps(ToMarkers(faps));
}

namespace {

FapMap ParseMap(const nlohmann::json& json, const std::string& source_name, const MarkerLayout& layout,
                const Fapu& fapu) {
  auto fail = [&](const std::string& expected) { return FormatError(source_name, {}, expected); };
  if (!json.is_object()) throw fail("a JSON object (a facecap FAP map)");
  if (json.value("format", "") != kFormatName)
    throw fail(std::string("\"format\": \"") + kFormatName + "\"");
  if (!json.contains("version") || !json["version"].is_number_integer())
    throw fail("an integer \"version\"");
  if (json["version"].get<int>() != kFormatVersion)
    throw fail("\"version\": " + std::to_string(kFormatVersion) + " (this file has version " +
               std::to_string(json["version"].get<int>()) + "; upgrade facecap to read it)");
  if (!json.contains("rows") || !json["rows"].is_array()) throw fail("a \"rows\" array");

  // Column of each facial marker: X holds the layout's facial markers in layout order.
  std::vector<std::string> names;
  Eigen::VectorXd x0(3 * static_cast<Eigen::Index>(layout.IndicesWithRole(MarkerRole::kFacial).size()));
  for (int index : layout.IndicesWithRole(MarkerRole::kFacial)) {
    const auto& marker = layout.markers[static_cast<std::size_t>(index)];
    if (!marker.neutral_mm)
      throw fail("facial marker \"" + marker.name + "\" of layout \"" + layout.name +
                 "\" to have neutral_mm (the map needs the neutral face X0)");
    x0.segment<3>(3 * static_cast<Eigen::Index>(names.size())) = *marker.neutral_mm;
    names.push_back(marker.name);
  }
  auto column_of = [&](const std::string& name) -> int {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return static_cast<int>(i);
    return -1;
  };

  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(FapCount(), x0.size());
  Eigen::VectorXd f0 = Eigen::VectorXd::Zero(FapCount());
  std::vector<bool> seen(static_cast<std::size_t>(FapCount()), false);
  int row_index = 0;
  for (const auto& row : json["rows"]) {
    std::string where = "rows[" + std::to_string(row_index++) + "]";
    if (!row.is_object() || !row.contains("fap") || !row["fap"].is_number_integer())
      throw fail(where + " to be an object with an integer \"fap\"");
    const int fap = row["fap"].get<int>();
    where += " (FAP " + std::to_string(fap) + ")";
    const int r = MarkerFapIndex(fap);
    if (r < 0) throw fail(where + ": fap to be one of the 38 marker FAPs (3–18, 31–42, 51–60)");
    if (seen[static_cast<std::size_t>(r)]) throw fail(where + ": each FAP to have one row (this one repeats)");
    seen[static_cast<std::size_t>(r)] = true;
    if (row.contains("f0")) {
      if (!row["f0"].is_number() || !std::isfinite(row["f0"].get<double>()))
        throw fail(where + ".f0 to be a finite number (FAPU)");
      f0[r] = row["f0"].get<double>();
    }
    if (!row.contains("terms") || !row["terms"].is_array()) throw fail(where + " to have a \"terms\" array");
    std::set<std::pair<int, int>> used;
    int term_index = 0;
    for (const auto& term : row["terms"]) {
      const std::string at = where + ".terms[" + std::to_string(term_index++) + "]";
      if (!term.is_object() || !term.contains("marker") || !term["marker"].is_string())
        throw fail(at + " to be an object with a string \"marker\"");
      const std::string marker = term["marker"].get<std::string>();
      const int column = column_of(marker);
      if (column < 0) {
        const bool exists = layout.Find(marker) >= 0;
        throw fail(at + ".marker \"" + marker + "\" to be a facial marker of layout \"" + layout.name + "\"" +
                   (exists ? " (it is a reference or other marker)" : " (no such marker)"));
      }
      const std::string axis = term.value("axis", "");
      if (axis != "x" && axis != "y" && axis != "z") throw fail(at + ".axis to be \"x\", \"y\" or \"z\"");
      const int component = axis[0] - 'x';
      if (!term.contains("weight") || !term["weight"].is_number() || !std::isfinite(term["weight"].get<double>()))
        throw fail(at + ".weight to be a finite number");
      if (!used.insert({column, component}).second)
        throw fail(at + ": " + marker + "." + axis + " to appear once per row (it repeats)");
      m(r, 3 * column + component) = term["weight"].get<double>();
    }
  }
  std::string missing;
  for (int r = 0; r < FapCount(); ++r)
    if (!seen[static_cast<std::size_t>(r)])
      missing += (missing.empty() ? "" : ", ") + std::to_string(MarkerFaps()[static_cast<std::size_t>(r)].id);
  if (!missing.empty()) throw fail("a row for each of the 38 marker FAPs (missing FAP " + missing + ")");
  return FapMap(std::move(names), std::move(m), std::move(x0), std::move(f0), fapu, layout.name);
}

}  // namespace

FapMap FapMap::FromJson(const std::string& text, const std::string& source_name, const MarkerLayout& layout,
                        const Fapu& fapu) {
  const nlohmann::json json = io::ParseJson(text, source_name);
  try {
    return ParseMap(json, source_name, layout, fapu);
  } catch (const nlohmann::json::exception& error) {
    throw FormatError(source_name, {}, std::string("a FAP map: ") + error.what());
  }
}

FapMap FapMap::Load(const std::filesystem::path& path, const MarkerLayout& layout, const Fapu& fapu) {
  return FromJson(io::ReadFileBytes(path), path.string(), layout, fapu);  // refuses FIFOs by name
}

std::string FapMap::ToJson() const {
  static constexpr const char* kAxes[] = {"x", "y", "z"};
  nlohmann::json json{{"format", kFormatName}, {"version", kFormatVersion}, {"layout", layout_name_}};
  json["rows"] = nlohmann::json::array();
  for (int r = 0; r < FapCount(); ++r) {
    nlohmann::json row{{"fap", fap_ids_[static_cast<std::size_t>(r)]}, {"terms", nlohmann::json::array()}};
    for (const Term& term : terms_[static_cast<std::size_t>(r)])
      row["terms"].push_back({{"marker", marker_names_[static_cast<std::size_t>(term.column / 3)]},
                              {"axis", kAxes[term.column % 3]},
                              {"weight", term.weight}});
    if (f0_[r] != 0.0) row["f0"] = f0_[r];
    json["rows"].push_back(row);
  }
  return json.dump(2) + "\n";
}

}  // namespace facecap::core
