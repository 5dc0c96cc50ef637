#include "training/evaluation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "core/error.h"
#include "training/error_decomposition.h"
#include "training/recognition.h"
#include "training/synthesis.h"
#include "training/trainer.h"

namespace facecap::train {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Per-class mean FAP vectors of the training frames: the targets of baselines (a) and (b).
// Classes without frames get the mean of all frames.
Eigen::MatrixXd ClassMeans(const prep::Corpus& corpus, const Model& model) {
  const std::string& emotion = model.emotion;
  const int classes = model.class_count();
  const auto d = static_cast<Eigen::Index>(corpus.fap_ids.size());
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(classes, d);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(classes);
  Eigen::VectorXd total = Eigen::VectorXd::Zero(d);
  double frames = 0;
  for (const auto* u : corpus.Select(emotion, "train")) {
    std::int64_t filled = 0, invalid = 0;
    const auto rows = UsableRows(*u, corpus.marker_names.size(), filled, invalid);
    const auto segments = model.Prepare(SegmentsOf(*u));
    std::size_t s = 0;
    for (const auto row : rows) {
      const double t = static_cast<double>(row) / corpus.fps;
      while (s + 1 < segments.size() && segments[s].end_s <= t) ++s;
      sum.row(segments[s].viseme) += u->faps.row(row);
      count[segments[s].viseme] += 1;
      total += u->faps.row(row).transpose();
      frames += 1;
    }
  }
  if (frames == 0) throw Error(corpus.path.string() + ": emotion \"" + emotion + "\" has no usable training frames");
  for (int c = 0; c < classes; ++c)
    sum.row(c) = count[c] > 0 ? Eigen::RowVectorXd(sum.row(c) / count[c]) : Eigen::RowVectorXd(total.transpose() / frames);
  return sum;
}

Eigen::MatrixXd PiecewiseConstant(const Eigen::MatrixXd& targets, const std::vector<core::Segment>& segments,
                                  const std::vector<double>& times) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(times.size()), targets.cols());
  std::size_t s = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    while (s + 1 < segments.size() && segments[s].end_s <= times[k]) ++s;
    out.row(static_cast<Eigen::Index>(k)) = targets.row(segments[s].viseme);
  }
  return out;
}

Eigen::MatrixXd LinearInterpolation(const Eigen::MatrixXd& targets, const std::vector<core::Segment>& segments,
                                    const std::vector<double>& times) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(times.size()), targets.cols());
  std::size_t s = 0;  // segments[s].centre <= t < segments[s + 1].centre
  for (std::size_t k = 0; k < times.size(); ++k) {
    const double t = times[k];
    while (s + 1 < segments.size() && segments[s + 1].centre_s() <= t) ++s;
    const auto& a = segments[s];
    if (t <= a.centre_s() || s + 1 == segments.size()) {
      out.row(static_cast<Eigen::Index>(k)) = targets.row(a.viseme);  // before the first / after the last centre: hold
      continue;
    }
    const auto& b = segments[s + 1];
    const double w = (t - a.centre_s()) / std::max(1e-12, b.centre_s() - a.centre_s());
    out.row(static_cast<Eigen::Index>(k)) = (1 - w) * targets.row(a.viseme) + w * targets.row(b.viseme);
  }
  return out;
}

double Pearson(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const double ma = a.mean(), mb = b.mean();
  const double sa = (a.array() - ma).matrix().norm(), sb = (b.array() - mb).matrix().norm();
  if (!(sa > 1e-12) || !(sb > 1e-12)) return kNaN;
  return (a.array() - ma).matrix().dot((b.array() - mb).matrix()) / (sa * sb);
}

// The markers the outer-lip FAPs 51–60 are measured on, except the chin (their reference).
std::vector<int> LipMarkerColumns(const prep::Corpus& corpus) {
  std::vector<int> out;
  if (!corpus.fap_map) return out;
  const auto& map = *corpus.fap_map;
  std::set<int> lip, chin;
  for (std::size_t r = 0; r < corpus.fap_ids.size(); ++r) {
    const int fap = corpus.fap_ids[r];
    for (Eigen::Index c = 0; c < map.m.cols(); ++c) {
      if (map.m(static_cast<Eigen::Index>(r), c) == 0) continue;
      if (fap >= 51 && fap <= 60) lip.insert(static_cast<int>(c / 3));
      if (fap == 3) chin.insert(static_cast<int>(c / 3));
    }
  }
  for (int m : lip)
    if (!chin.count(m)) out.push_back(m);
  return out;
}

struct Accumulator {
  std::string method;
  std::vector<Eigen::MatrixXd> predicted;  // per test utterance, usable rows × 38
};

}  // namespace

const MethodScores* EmotionEvaluation::Find(const std::string& method) const {
  for (const auto& m : methods)
    if (m.method == method) return &m;
  return nullptr;
}

Evaluation Evaluate(const prep::Corpus& corpus, const std::vector<Model>& models, const EvalOptions& options) {
  if (models.empty()) throw Error("evaluation: no models");
  Evaluation evaluation;
  evaluation.corpus = corpus.path.string();
  const Model* neutral = nullptr;
  for (const auto& m : models)
    if (m.emotion == "neutral") neutral = &m;
  std::optional<core::FapMap> fap_map;
  if (corpus.fap_map && corpus.fapu) fap_map = corpus.fap_map->ToFapMap(*corpus.fapu);
  const std::vector<int> lips = LipMarkerColumns(corpus);
  std::vector<int> lip_corpus_columns;  // the lip markers' columns in the corpus marker order
  if (corpus.fap_map)
    for (int m : lips) {
      const auto& name = corpus.fap_map->marker_names[static_cast<std::size_t>(m)];
      const auto it = std::find(corpus.marker_names.begin(), corpus.marker_names.end(), name);
      if (it != corpus.marker_names.end()) lip_corpus_columns.push_back(static_cast<int>(it - corpus.marker_names.begin()));
    }

  for (const Model& model : models) {
    if (std::abs(model.fps - corpus.fps) > 1e-9 * corpus.fps)
      throw Error("model " + model.emotion + ": trained at " + std::to_string(model.fps) + " Hz, the corpus is " +
                  std::to_string(corpus.fps) + " Hz");
    if (model.corpus_class_count() != static_cast<int>(corpus.viseme_classes.size()) ||
        !std::equal(corpus.viseme_classes.begin(), corpus.viseme_classes.end(), model.visemes.begin()))
      throw Error("model " + model.emotion + ": its viseme classes differ from the corpus's");
    const auto test = corpus.Select(model.emotion, "test");
    if (test.empty())
      throw Error(corpus.path.string() + ": no test utterances of emotion \"" + model.emotion +
                  "\" (export the corpus with --test-sentences >= 1)");
    EmotionEvaluation e;
    e.emotion = model.emotion;
    e.test_utterances = static_cast<int>(test.size());
    e.components = model.pca.count();
    e.explained_variance_ratio.assign(model.pca.explained_variance_ratio.data(),
                                      model.pca.explained_variance_ratio.data() + model.pca.explained_variance_ratio.size());
    for (const auto& c : model.components) {
      e.training_curves.push_back(c.curve);
      e.best_iterations.push_back(c.best_iteration);
    }
    const Eigen::MatrixXd targets = ClassMeans(corpus, model);
    std::vector<Accumulator> methods{{"cohen-massaro", {}}, {"piecewise-constant", {}}, {"linear", {}}};
    if (neutral && neutral != &model) methods.push_back({"neutral-model", {}});
    std::vector<Eigen::MatrixXd> measured;
    std::vector<std::vector<std::int64_t>> used_rows;
    std::vector<const prep::CorpusUtterance*> used;
    for (const auto* u : test) {
      std::int64_t filled = 0, invalid = 0;
      auto rows = UsableRows(*u, corpus.marker_names.size(), filled, invalid);
      if (rows.empty()) continue;
      const auto segments = model.Prepare(SegmentsOf(*u));
      for (const auto& s : segments)
        if (!model.ClassFitted(s.viseme) && !options.allow_unseen_visemes)
          throw Error("test utterance " + u->id + " has viseme \"" + model.visemes[static_cast<std::size_t>(s.viseme)] +
                      "\", which model " + model.emotion +
                      " never saw in training (record it in a training sentence, or allow the documented fallback "
                      "with --allow-unseen)");
      const UtterancePlan plan = UtterancePlan::Make(segments, rows, corpus.fps);
      measured.push_back(SelectRows(u->faps, rows));
      methods[0].predicted.push_back(model.pca.Reconstruct(PredictScores(model, plan)));
      methods[1].predicted.push_back(PiecewiseConstant(targets, segments, plan.times_s));
      methods[2].predicted.push_back(LinearInterpolation(targets, segments, plan.times_s));
      if (methods.size() > 3) methods[3].predicted.push_back(neutral->pca.Reconstruct(PredictScores(*neutral, plan)));
      used_rows.push_back(rows);
      used.push_back(u);
      e.test_frames += static_cast<std::int64_t>(rows.size());
      if (e.examples.size() < 2) {
        TrajectoryExample ex;
        ex.utterance = u->id;
        ex.fps = corpus.fps;
        ex.fap_ids = {3, 52, 53, 16};
        std::vector<Eigen::Index> cols;
        for (int id : ex.fap_ids)
          cols.push_back(std::find(corpus.fap_ids.begin(), corpus.fap_ids.end(), id) - corpus.fap_ids.begin());
        const auto n = static_cast<Eigen::Index>(rows.size());
        ex.measured.resize(n, 4);
        ex.predicted.resize(n, 4);
        ex.baseline.resize(n, 4);
        for (int j = 0; j < 4; ++j) {
          ex.measured.col(j) = measured.back().col(cols[static_cast<std::size_t>(j)]);
          ex.predicted.col(j) = methods[0].predicted.back().col(cols[static_cast<std::size_t>(j)]);
          ex.baseline.col(j) = methods[1].predicted.back().col(cols[static_cast<std::size_t>(j)]);
        }
        e.examples.push_back(std::move(ex));
      }
    }
    if (measured.empty()) throw Error("emotion " + model.emotion + ": no usable frames in the test utterances");
    Eigen::Index total = 0;
    for (const auto& m : measured) total += m.rows();
    Eigen::MatrixXd all_measured(total, static_cast<Eigen::Index>(corpus.fap_ids.size()));
    {
      Eigen::Index at = 0;
      for (const auto& m : measured) {
        all_measured.middleRows(at, m.rows()) = m;
        at += m.rows();
      }
    }
    const Eigen::MatrixXd measured_scores = model.pca.Project(all_measured);
    for (const auto& method : methods) {
      Eigen::MatrixXd all(total, all_measured.cols());
      Eigen::Index at = 0;
      for (const auto& p : method.predicted) {
        all.middleRows(at, p.rows()) = p;
        at += p.rows();
      }
      MethodScores scores;
      scores.method = method.method;
      scores.rmse_fapu = std::sqrt((all - all_measured).squaredNorm() / static_cast<double>(all.size()));
      scores.dynamic_rmse_fapu = UtteranceCentredRmse(method.predicted, measured);
      const Eigen::MatrixXd predicted_scores = model.pca.Project(all);
      for (int k = 0; k < model.pca.count(); ++k)
        scores.component_correlation.push_back(Pearson(predicted_scores.col(k), measured_scores.col(k)));
      for (Eigen::Index f = 0; f < all.cols(); ++f) scores.fap_correlation.push_back(Pearson(all.col(f), all_measured.col(f)));
      scores.lip_rmse_mm = kNaN;
      if (fap_map && !lip_corpus_columns.empty() && used.front()->markers.size() != 0) {
        double sum = 0;
        std::int64_t n = 0;
        for (std::size_t i = 0; i < used.size(); ++i) {
          const auto& rows = used_rows[i];
          const Eigen::MatrixXd markers = fap_map->ToMarkerFrames(method.predicted[i]);
          for (std::size_t r = 0; r < rows.size(); ++r)
            for (std::size_t j = 0; j < lips.size(); ++j) {
              const int from = lips[j], to = lip_corpus_columns[j];
              double d2 = 0;
              for (int axis = 0; axis < 3; ++axis) {
                const double diff = markers(static_cast<Eigen::Index>(r), 3 * from + axis) -
                                    static_cast<double>(used[i]->markers(rows[r], 3 * to + axis));
                d2 += diff * diff;
              }
              if (std::isfinite(d2)) {
                sum += d2;
                ++n;
              }
            }
        }
        if (n > 0) scores.lip_rmse_mm = std::sqrt(sum / static_cast<double>(n));
      }
      e.methods.push_back(std::move(scores));
    }
    if (options.keep_predictions) {
      for (const auto* u : used) e.held_out.utterances.push_back(u->id);
      e.held_out.rows = std::move(used_rows);
      e.held_out.measured = std::move(measured);
      for (auto& method : methods) e.held_out.predicted.push_back(std::move(method.predicted));
    }
    evaluation.emotions.push_back(std::move(e));
  }
  if (options.recognition && models.size() >= 2) evaluation.recognition = RecogniseEmotions(corpus, models);
  return evaluation;
}

nlohmann::ordered_json Evaluation::ToJson() const {
  nlohmann::ordered_json j;
  j["corpus"] = corpus;
  j["emotions"] = nlohmann::ordered_json::array();
  const auto number = [](double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); };
  const auto numbers = [&](const std::vector<double>& v) {
    nlohmann::ordered_json a = nlohmann::ordered_json::array();
    for (double x : v) a.push_back(number(x));
    return a;
  };
  for (const auto& e : emotions) {
    nlohmann::ordered_json je{{"emotion", e.emotion}, {"test_utterances", e.test_utterances},
                              {"test_frames", e.test_frames}, {"components", e.components}};
    je["methods"] = nlohmann::ordered_json::array();
    for (const auto& m : e.methods)
      je["methods"].push_back({{"method", m.method},
                               {"rmse_fapu", number(m.rmse_fapu)},
                               {"dynamic_rmse_fapu", number(m.dynamic_rmse_fapu)},
                               {"lip_rmse_mm", number(m.lip_rmse_mm)},
                               {"component_correlation", numbers(m.component_correlation)},
                               {"fap_correlation", numbers(m.fap_correlation)}});
    je["best_iterations"] = e.best_iterations;
    j["emotions"].push_back(je);
  }
  if (recognition) {
    nlohmann::ordered_json r;
    r["features"] = recognition->features;
    r["features_description"] = recognition->features_description;
    r["timing"] = recognition->timing;
    r["checks"] = nlohmann::ordered_json::array();
    for (const RecognitionCheck& c : recognition->checks) {
      nlohmann::ordered_json jc;
      jc["name"] = c.name;
      jc["emotions"] = c.emotions;
      jc["recorded"] = TableToJson(c.recorded);
      jc["recorded"]["sentences"] = c.recorded_sentences;
      jc["recorded"]["validation"] = "leave-one-sentence-out";
      jc["synthesised"] = TableToJson(c.synthesised);
      jc["synthesised"]["sentences"] = c.synthesised_sentences;
      jc["synthesised"]["classifier_utterances"] = c.classifier_utterances;
      jc["classifier"] = c.classifier;
      r["checks"].push_back(jc);
    }
    j["recognition"] = r;
  }
  return j;
}

}  // namespace facecap::train
