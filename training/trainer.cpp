#include "training/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <set>

#include "core/error.h"
#include "core/options.h"
#include "core/parallel.h"
#include "core/take.h"
#include "training/error_decomposition.h"
#include "training/synthesis.h"

namespace facecap::train {
namespace {

std::uint64_t Mix(std::uint64_t x) {  // splitmix64 finaliser
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// FNV-1a of the sentence id keyed by the seed: the same validation sentences on every platform.
std::uint64_t SentenceRank(std::uint64_t seed, const std::string& id) {
  std::uint64_t h = 0xcbf29ce484222325ULL ^ Mix(seed ^ 0x5eed);
  for (unsigned char c : id) h = (h ^ c) * 0x100000001b3ULL;
  return Mix(h);
}

std::vector<FitData> ComponentData(const std::vector<const prep::CorpusUtterance*>& utterances,
                                   const std::vector<UtterancePlan>& plans, const Pca& pca, int component) {
  std::vector<FitData> data;
  for (std::size_t i = 0; i < utterances.size(); ++i) {
    FitData d;
    d.plan = &plans[i];
    const Eigen::MatrixXd scores = pca.Project(SelectRows(utterances[i]->faps, plans[i].rows));
    d.values.assign(scores.col(component).data(), scores.col(component).data() + scores.rows());
    data.push_back(std::move(d));
  }
  return data;
}

double FapRmse(const Model& model, const std::vector<const prep::CorpusUtterance*>& utterances,
               const std::vector<UtterancePlan>& plans) {
  double sum = 0.0;
  std::int64_t count = 0;
  for (std::size_t i = 0; i < utterances.size(); ++i) {
    const Eigen::MatrixXd predicted = model.pca.Reconstruct(PredictScores(model, plans[i]));
    const Eigen::MatrixXd measured = SelectRows(utterances[i]->faps, plans[i].rows);
    sum += (predicted - measured).squaredNorm();
    count += measured.size();
  }
  return count ? std::sqrt(sum / static_cast<double>(count)) : 0.0;
}

}  // namespace

std::vector<core::Segment> SegmentsOf(const prep::CorpusUtterance& u) {
  std::vector<core::Segment> segments;
  for (std::size_t i = 0; i < u.visemes.size(); ++i)
    segments.push_back({u.visemes[i].start_s, u.visemes[i].end_s, u.viseme_class[i]});
  return segments;
}

std::vector<std::int64_t> UsableRows(const prep::CorpusUtterance& u, std::size_t markers, std::int64_t& filled,
                                     std::int64_t& invalid) {
  std::vector<std::int64_t> rows;
  for (std::int64_t f = 0; f < u.frames(); ++f) {
    bool bad = !u.faps.row(f).allFinite(), any_filled = false;
    if (!u.flags.empty())
      for (std::size_t m = 0; m < markers; ++m) {
        const std::uint8_t flag = u.flags[static_cast<std::size_t>(f) * markers + m];
        bad = bad || (flag & static_cast<std::uint8_t>(core::SampleFlag::kInvalid));
        any_filled = any_filled || (flag & static_cast<std::uint8_t>(core::SampleFlag::kFilled));
      }
    if (bad) {
      ++invalid;
      continue;
    }
    if (any_filled) ++filled;
    rows.push_back(f);
  }
  return rows;
}

void TrainOptions::Check() const {
  pca.Check();
  fit.Check();
  CheckOption(validation_share > 0 && validation_share <= 0.5, "train", "validation_share", validation_share,
              "must be in (0, 0.5]");
  CheckOption(threads >= 0, "train", "threads", threads, "must be >= 0 (0 = all cores)");
  CheckOption(frame_stride >= 1, "train", "frame_stride", frame_stride, "must be >= 1");
}

Eigen::MatrixXd SelectRows(const Eigen::MatrixXd& faps, const std::vector<std::int64_t>& rows) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows.size()), faps.cols());
  for (std::size_t r = 0; r < rows.size(); ++r) out.row(static_cast<Eigen::Index>(r)) = faps.row(rows[r]);
  return out;
}

EmotionData PrepareEmotion(const prep::Corpus& corpus, const std::string& emotion, const TrainOptions& options) {
  const auto all = corpus.Select(emotion, "");
  if (all.empty()) {
    std::string have;
    for (const auto& e : corpus.Emotions()) have += (have.empty() ? "" : ", ") + e;
    throw Error(corpus.path.string() + ": no utterances of emotion \"" + emotion + "\" (the corpus has: " +
                (have.empty() ? "none" : have) + ")");
  }
  std::set<std::string> sentences;
  for (const auto* u : all)
    if (u->split == "train") sentences.insert(u->sentence_id);
  if (sentences.size() < 2)
    throw Error(corpus.path.string() + ": emotion \"" + emotion + "\" has " + std::to_string(sentences.size()) +
                " training sentence(s); training needs at least 2 (one to fit, one held out for early "
                "stopping) — record more sentences or export with fewer test sentences");
  std::vector<std::pair<std::uint64_t, std::string>> ranked;
  for (const auto& s : sentences) ranked.emplace_back(SentenceRank(options.seed, s), s);
  std::sort(ranked.begin(), ranked.end());
  const auto held = static_cast<std::size_t>(std::clamp<long>(
      std::lround(options.validation_share * static_cast<double>(sentences.size())), 1, static_cast<long>(sentences.size()) - 1));
  std::set<std::string> validation;
  for (std::size_t i = 0; i < held; ++i) validation.insert(ranked[i].second);

  EmotionData data;
  data.emotion = emotion;
  const std::size_t markers = corpus.marker_names.size();
  for (const auto* u : all) {
    if (u->split != "train") continue;
    auto rows = UsableRows(*u, markers, data.filled_frames, data.invalid_frames_excluded);
    if (options.frame_stride > 1 && !validation.count(u->sentence_id)) {
      std::vector<std::int64_t> kept;
      for (std::size_t r = 0; r < rows.size(); r += static_cast<std::size_t>(options.frame_stride)) kept.push_back(rows[r]);
      rows = std::move(kept);
    }
    if (rows.empty()) continue;
    const int classes = static_cast<int>(corpus.viseme_classes.size());
    UtterancePlan plan = UtterancePlan::Make(MarkEdges(SegmentsOf(*u), 0, classes, classes + 1), std::move(rows), corpus.fps);
    if (validation.count(u->sentence_id)) {
      data.validation.push_back(u);
      data.validation_plans.push_back(std::move(plan));
    } else {
      data.train.push_back(u);
      data.train_plans.push_back(std::move(plan));
    }
  }
  if (data.train.empty() || data.validation.empty())
    throw Error(corpus.path.string() + ": emotion \"" + emotion +
                "\" has no usable frames in its training or validation utterances (all frames missing or invalid)");
  return data;
}

std::vector<Model> TrainModels(const prep::Corpus& corpus, const TrainOptions& options, const TrainProgress& progress,
                               const JobControl* job) {
  options.Check();
  if (options.remove_utterance_offsets) {
    prep::Corpus centred = corpus;
    RemoveTrainingUtteranceOffsets(centred);
    TrainOptions rest = options;
    rest.remove_utterance_offsets = false;
    return TrainModels(centred, rest, progress, job);
  }
  const auto started = std::chrono::steady_clock::now();
  std::vector<std::string> emotions = options.emotions.empty() ? corpus.Emotions() : options.emotions;
  std::vector<EmotionData> data;
  std::vector<Model> models;
  for (const auto& emotion : emotions) {
    data.push_back(PrepareEmotion(corpus, emotion, options));
    const EmotionData& d = data.back();
    std::vector<Eigen::MatrixXd> blocks;
    Eigen::Index rows = 0;
    for (std::size_t i = 0; i < d.train.size(); ++i) {
      blocks.push_back(SelectRows(d.train[i]->faps, d.train_plans[i].rows));
      rows += blocks.back().rows();
    }
    Eigen::MatrixXd samples(rows, static_cast<Eigen::Index>(corpus.fap_ids.size()));
    Eigen::Index at = 0;
    for (const auto& b : blocks) {
      samples.middleRows(at, b.rows()) = b;
      at += b.rows();
    }
    Model model;
    model.emotion = emotion;
    model.fps = corpus.fps;
    model.fap_ids = corpus.fap_ids;
    model.fapu = corpus.fapu;
    model.visemes = WithEdgeClasses(corpus.viseme_classes);
    model.fap_map = corpus.fap_map;
    model.pca = FitPca(samples, options.pca);
    model.components.resize(static_cast<std::size_t>(model.pca.count()));
    model.training.corpus = corpus.path.string();
    model.training.seed = options.seed;
    for (const auto* u : d.train) model.training.train_utterances.push_back(u->id);
    for (const auto* u : d.validation) model.training.validation_utterances.push_back(u->id);
    model.training.train_frames = rows;
    model.training.filled_frames = d.filled_frames;
    model.training.invalid_frames_excluded = d.invalid_frames_excluded;
    models.push_back(std::move(model));
  }

  // One task per (emotion, component); workers take the next task until none is left.
  std::vector<std::pair<std::size_t, int>> tasks;
  for (std::size_t e = 0; e < models.size(); ++e)
    for (int k = 0; k < models[e].pca.count(); ++k) tasks.emplace_back(e, k);
  std::mutex mutex;  // serialises progress
  const auto report = [&](const TrainEvent& event) {
    if (!progress) return;
    const std::lock_guard lock(mutex);
    progress(event);
  };
  // The first failure (or a cancel) skips the tasks not yet started and is rethrown here.
  const int threads = options.threads > 0 ? options.threads : core::HardwareThreads();
  core::ParallelFor(tasks.size(), threads, [&](std::size_t t) {
    const auto [e, k] = tasks[t];
    if (job && job->cancel.cancelled()) throw CancelledError();
    Model& model = models[e];
    const EmotionData& d = data[e];
    const auto train = ComponentData(d.train, d.train_plans, model.pca, k);
    const auto heldout = ComponentData(d.validation, d.validation_plans, model.pca, k);
    TrainEvent event{model.emotion, k, model.pca.count(), {}, false};
    ComponentFit fit = FitComponent(train, heldout, model.class_count(), options.fit, [&](const IterationRecord& r) {
      event.record = r;
      report(event);
    });
    ComponentModel& c = model.components[static_cast<std::size_t>(k)];
    c.coarticulation = std::move(fit.parameters);
    c.frames_per_class = std::move(fit.frames_per_class);
    c.curve = std::move(fit.curve);
    c.best_iteration = fit.best_iteration;
    c.iterations = fit.iterations;
    c.stop_reason = std::move(fit.stop_reason);
    c.seconds = fit.seconds;
    event.finished = true;
    for (const auto& r : c.curve)
      if (r.iteration == c.best_iteration) event.record = r;
    report(event);
    if (job) job->Report("train", static_cast<double>(t + 1) / static_cast<double>(tasks.size()));
  });

  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  for (std::size_t e = 0; e < models.size(); ++e) {
    models[e].training.train_rmse_fapu = FapRmse(models[e], data[e].train, data[e].train_plans);
    models[e].training.validation_rmse_fapu = FapRmse(models[e], data[e].validation, data[e].validation_plans);
    models[e].training.seconds = seconds;
  }
  return models;
}

}  // namespace facecap::train
