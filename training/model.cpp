#include "training/model.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/json_text.h"
#include "core/io/file_util.h"
#include "core/mpeg4/fap_table.h"

namespace facecap::train {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

// Load limits (docs/model-format.md): far beyond anything training produces (FAPU values are in
// the hundreds, fitted rates below 1e7), small enough that synthesis cannot overflow.
constexpr double kMaxValue = 1e9;
constexpr double kMaxRate = core::kMaxDominanceRate;
static_assert(core::kMaxDominanceMagnitude == kMaxRate, "one limit for magnitudes and rates in model files");

// Walks a parsed model with the key path of every value at hand, so each complaint says where.
class Checked {
 public:
  Checked(const json& value, std::string path, const std::string& source)
      : value_(value), path_(std::move(path)), source_(source) {}

  [[noreturn]] void Fail(const std::string& expected) const {
    throw FormatError(source_, {}, (path_.empty() ? std::string("model") : path_) + ": expected " + expected);
  }
  Checked operator[](const char* key) const {
    if (!value_.is_object()) Fail("an object");
    const auto it = value_.find(key);
    const std::string path = path_.empty() ? key : path_ + "." + key;
    if (it == value_.end()) Checked(value_, path, source_).Fail("this key (missing)");
    return Checked(*it, path, source_);
  }
  bool Has(const char* key) const { return value_.is_object() && value_.contains(key) && !value_[key].is_null(); }
  Checked At(std::size_t i) const { return Checked(value_[i], path_ + "[" + std::to_string(i) + "]", source_); }
  std::size_t Size(std::optional<std::size_t> expected = std::nullopt) const {
    if (!value_.is_array()) Fail("an array");
    if (expected && value_.size() != *expected)
      Fail(std::to_string(*expected) + " entries, found " + std::to_string(value_.size()));
    return value_.size();
  }
  double Number() const {
    if (!value_.is_number()) Fail("a number");
    const double v = value_.get<double>();
    if (!std::isfinite(v)) Fail("a finite number");
    return v;
  }
  // Values a trained model can hold with room to spare; anything larger would overflow synthesis.
  std::vector<double> Bounded(std::optional<std::size_t> expected, double limit) const {
    std::vector<double> out = Numbers(expected);
    for (std::size_t i = 0; i < out.size(); ++i)
      if (std::abs(out[i]) > limit) At(i).Fail("a magnitude <= " + io::FormatDouble(limit));
    return out;
  }
  double Positive() const {
    const double v = Number();
    if (!(v > 0)) Fail("a number > 0");
    return v;
  }
  std::int64_t Integer() const {
    if (!value_.is_number_integer()) Fail("an integer");
    return value_.get<std::int64_t>();
  }
  std::string String() const {
    if (!value_.is_string()) Fail("a string");
    return value_.get<std::string>();
  }
  std::vector<double> Numbers(std::optional<std::size_t> expected = std::nullopt) const {
    std::vector<double> out(Size(expected));
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = At(i).Number();
    return out;
  }
  std::vector<std::string> Strings() const {
    std::vector<std::string> out(Size());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = At(i).String();
    return out;
  }

 private:
  const json& value_;
  std::string path_;
  const std::string& source_;
};

Eigen::VectorXd Vector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}
std::vector<double> Values(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

ordered_json FapuJson(const core::Fapu& f) {
  return {{"irisd0", f.irisd0}, {"es0", f.es0}, {"ens0", f.ens0}, {"mns0", f.mns0}, {"mw0", f.mw0}};
}

ordered_json ComponentJson(const ComponentModel& c) {
  ordered_json j;
  j["target"] = c.coarticulation.target;
  std::vector<double> a, theta, phi, alpha;
  for (const auto& d : c.coarticulation.dominance) {
    a.push_back(d.magnitude);
    theta.push_back(d.theta);
    phi.push_back(d.phi);
    alpha.push_back(d.alpha);
  }
  j["magnitude"] = a;
  j["theta"] = theta;
  j["phi"] = phi;
  j["alpha"] = alpha;
  j["frames"] = c.frames_per_class;
  return j;
}

ordered_json CurveJson(const ComponentModel& c) {
  ordered_json curve = ordered_json::array();
  for (const auto& r : c.curve)
    curve.push_back({{"iteration", r.iteration}, {"train_rmse", r.train_rmse}, {"heldout_rmse", r.heldout_rmse}});
  return {{"iterations", curve},       {"best_iteration", c.best_iteration}, {"solver_iterations", c.iterations},
          {"stop_reason", c.stop_reason}, {"seconds", c.seconds}};
}

ComponentModel ReadComponent(const Checked& j, const Checked& t, std::size_t classes) {
  ComponentModel c;
  const auto target = j["target"].Bounded(classes, kMaxValue);
  const auto a = j["magnitude"].Bounded(classes, kMaxRate);
  const auto theta = j["theta"].Bounded(classes, kMaxRate);
  const auto phi = j["phi"].Bounded(classes, kMaxRate);
  const auto alpha = j["alpha"].Numbers(classes);
  const auto frames = j["frames"];
  frames.Size(classes);
  c.coarticulation.target = target;
  for (std::size_t v = 0; v < classes; ++v) {
    if (!(a[v] > 0)) j["magnitude"].At(v).Fail("a magnitude > 0");
    if (!(theta[v] > 0)) j["theta"].At(v).Fail("a rate > 0 (s^-alpha)");
    if (!(phi[v] > 0)) j["phi"].At(v).Fail("a rate > 0 (s^-alpha)");
    if (!(alpha[v] >= core::kMinDominanceAlpha && alpha[v] <= core::kMaxDominanceAlpha))
      j["alpha"].At(v).Fail("a shape in " + core::DominanceAlphaRange());
    c.coarticulation.dominance.push_back({a[v], theta[v], phi[v], alpha[v]});
    const auto n = frames.At(v).Integer();
    if (n < 0) frames.At(v).Fail("a frame count >= 0");
    c.frames_per_class.push_back(n);
  }
  const auto curve = t["iterations"];
  for (std::size_t i = 0; i < curve.Size(); ++i) {
    const auto r = curve.At(i);
    c.curve.push_back({static_cast<int>(r["iteration"].Integer()), r["train_rmse"].Number(), r["heldout_rmse"].Number()});
  }
  c.best_iteration = static_cast<int>(t["best_iteration"].Integer());
  c.iterations = static_cast<int>(t["solver_iterations"].Integer());
  c.stop_reason = t["stop_reason"].String();
  c.seconds = t["seconds"].Number();
  return c;
}

}  // namespace

std::vector<std::string> WithEdgeClasses(std::vector<std::string> classes) {
  classes.push_back(kLeadingSilence);
  classes.push_back(kTrailingSilence);
  return classes;
}

std::vector<core::Segment> MarkEdges(std::vector<core::Segment> segments, int silence, int leading, int trailing) {
  std::size_t first = 0, last = segments.size();
  while (first < segments.size() && segments[first].viseme == silence) ++first;
  if (first == segments.size()) return segments;
  while (last > first && segments[last - 1].viseme == silence) --last;
  for (std::size_t i = 0; i < first; ++i) segments[i].viseme = leading;
  for (std::size_t i = last; i < segments.size(); ++i) segments[i].viseme = trailing;
  return segments;
}

std::vector<core::Segment> Model::Prepare(std::vector<core::Segment> segments) const {
  const int leading = ClassIndex(kLeadingSilence), trailing = ClassIndex(kTrailingSilence);
  if (leading < 0 || trailing < 0) return segments;
  return MarkEdges(std::move(segments), 0, leading, trailing);
}

int Model::corpus_class_count() const {
  return class_count() - (ClassIndex(kLeadingSilence) >= 0 ? 1 : 0) - (ClassIndex(kTrailingSilence) >= 0 ? 1 : 0);
}

int Model::ClassIndex(const std::string& name) const {
  const auto it = std::find(visemes.begin(), visemes.end(), name);
  return it == visemes.end() ? -1 : static_cast<int>(it - visemes.begin());
}

bool Model::ClassFitted(int v) const {
  if (components.empty()) return false;
  return std::all_of(components.begin(), components.end(), [v](const ComponentModel& c) { return c.Fitted(v); });
}

std::string ModelToJson(const Model& model) {
  ordered_json j;
  j["format"] = kModelFormat;
  j["version"] = kModelVersion;
  j["emotion"] = model.emotion;
  j["fps"] = model.fps;
  j["fap_ids"] = model.fap_ids;
  j["fapu"] = model.fapu ? FapuJson(*model.fapu) : ordered_json(nullptr);
  ordered_json pca;
  pca["mean"] = Values(model.pca.mean);
  pca["components"] = ordered_json::array();
  for (int k = 0; k < model.pca.count(); ++k) pca["components"].push_back(Values(model.pca.components.row(k).transpose()));
  pca["explained_variance"] = Values(model.pca.explained_variance);
  pca["explained_variance_ratio"] = Values(model.pca.explained_variance_ratio);
  j["pca"] = pca;
  j["visemes"] = model.visemes;
  ordered_json co;
  co["type"] = "cohen-massaro";
  co["formulation"] = "docs/model.md section 3; z(t) = sum T_i D_i(t) / sum D_i(t)";
  co["components"] = ordered_json::array();
  for (const auto& c : model.components) co["components"].push_back(ComponentJson(c));
  j["coarticulation"] = co;
  if (model.fap_map) {
    ordered_json map;
    map["layout"] = model.fap_map->layout;
    map["marker_names"] = model.fap_map->marker_names;
    map["m"] = ordered_json::array();
    for (Eigen::Index r = 0; r < model.fap_map->m.rows(); ++r) map["m"].push_back(Values(model.fap_map->m.row(r).transpose()));
    map["x0"] = Values(model.fap_map->x0);
    map["f0"] = Values(model.fap_map->f0);
    j["fap_map"] = map;
  }
  const TrainingSummary& t = model.training;
  ordered_json training;
  training["corpus"] = t.corpus;
  training["seed"] = t.seed;
  training["train_utterances"] = t.train_utterances;
  training["validation_utterances"] = t.validation_utterances;
  training["train_frames"] = t.train_frames;
  training["filled_frames"] = t.filled_frames;
  training["invalid_frames_excluded"] = t.invalid_frames_excluded;
  training["train_rmse_fapu"] = t.train_rmse_fapu;
  training["validation_rmse_fapu"] = t.validation_rmse_fapu;
  training["seconds"] = t.seconds;
  training["components"] = ordered_json::array();
  for (const auto& c : model.components) training["components"].push_back(CurveJson(c));
  j["training"] = training;
  return j.dump(1) + "\n";
}

Model ModelFromJson(const std::string& text, const std::string& source) {
  const json parsed = io::ParseJson(text, source);
  const Checked root(parsed, "", source);
  if (!parsed.is_object()) root.Fail("a JSON object");
  if (root["format"].String() != kModelFormat) root["format"].Fail(std::string("\"") + kModelFormat + "\"");
  const auto version = root["version"].Integer();
  if (version != kModelVersion)
    root["version"].Fail("version " + std::to_string(kModelVersion) + " (this facecap reads model version " +
                         std::to_string(kModelVersion) + "; found " + std::to_string(version) + ")");
  Model model;
  model.emotion = root["emotion"].String();
  model.fps = root["fps"].Positive();
  for (std::size_t i = 0; i < root["fap_ids"].Size(); ++i) model.fap_ids.push_back(static_cast<int>(root["fap_ids"].At(i).Integer()));
  if (model.fap_ids != core::MarkerFapIds()) root["fap_ids"].Fail("the 38 marker FAPs 3-18, 31-42, 51-60 in that order");
  const std::size_t d = model.fap_ids.size();
  if (root.Has("fapu")) {
    const auto f = root["fapu"];
    model.fapu = core::Fapu{f["irisd0"].Positive(), f["es0"].Positive(), f["ens0"].Positive(), f["mns0"].Positive(),
                            f["mw0"].Positive()};
  }
  const auto pca = root["pca"];
  model.pca.mean = Vector(pca["mean"].Bounded(d, kMaxValue));
  const std::size_t k = pca["components"].Size();
  if (k == 0 || k > d) pca["components"].Fail("1 to " + std::to_string(d) + " components");
  model.pca.components.resize(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(d));
  for (std::size_t i = 0; i < k; ++i) model.pca.components.row(static_cast<Eigen::Index>(i)) = Vector(pca["components"].At(i).Bounded(d, kMaxValue)).transpose();
  model.pca.explained_variance = Vector(pca["explained_variance"].Numbers(d));
  model.pca.explained_variance_ratio = Vector(pca["explained_variance_ratio"].Numbers(d));
  model.visemes = root["visemes"].Strings();
  if (model.visemes.empty()) root["visemes"].Fail("at least one viseme class");
  const auto co = root["coarticulation"];
  if (co["type"].String() != "cohen-massaro") co["type"].Fail("\"cohen-massaro\"");
  const auto training = root["training"];
  co["components"].Size(k);
  training["components"].Size(k);
  for (std::size_t i = 0; i < k; ++i)
    model.components.push_back(ReadComponent(co["components"].At(i), training["components"].At(i), model.visemes.size()));
  if (root.Has("fap_map")) {
    const auto m = root["fap_map"];
    prep::CorpusFapMap map;
    map.layout = m.Has("layout") ? m["layout"].String() : std::string();
    map.marker_names = m["marker_names"].Strings();
    const std::size_t n3 = 3 * map.marker_names.size();
    map.m.resize(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(n3));
    m["m"].Size(d);
    for (std::size_t r = 0; r < d; ++r) map.m.row(static_cast<Eigen::Index>(r)) = Vector(m["m"].At(r).Numbers(n3)).transpose();
    map.x0 = Vector(m["x0"].Numbers(n3));
    map.f0 = Vector(m["f0"].Numbers(d));
    model.fap_map = std::move(map);
  }
  TrainingSummary& t = model.training;
  t.corpus = training["corpus"].String();
  t.seed = static_cast<std::uint64_t>(training["seed"].Integer());
  t.train_utterances = training["train_utterances"].Strings();
  t.validation_utterances = training["validation_utterances"].Strings();
  t.train_frames = training["train_frames"].Integer();
  t.filled_frames = training["filled_frames"].Integer();
  t.invalid_frames_excluded = training["invalid_frames_excluded"].Integer();
  t.train_rmse_fapu = training["train_rmse_fapu"].Number();
  t.validation_rmse_fapu = training["validation_rmse_fapu"].Number();
  t.seconds = training["seconds"].Number();
  return model;
}

void SaveModel(const Model& model, const std::filesystem::path& path) {
  io::WriteFileAtomically(path, ModelToJson(model));
}

Model LoadModel(const std::filesystem::path& path) {
  return ModelFromJson(io::ReadFileBytes(path), path.string());
}

}  // namespace facecap::train
