#include "training/synthesis.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <set>

#include <time.h>

#include "core/error.h"
#include "core/memory.h"
#include "core/parallel.h"
#include "training/synthesis_reach.h"
#include "training/synthesis_tiles.h"
#include "training/values_avx2.h"

namespace facecap::train {
namespace {

using Block = std::array<double, kClassBlockSize>;

std::vector<Block> BlocksOf(const ComponentModel& c) {
  std::vector<Block> blocks(c.coarticulation.target.size());
  for (std::size_t v = 0; v < blocks.size(); ++v)
    ToBlock(c.coarticulation.target[v], c.coarticulation.dominance[v], blocks[v].data());
  return blocks;
}

bool IsSilence(const std::string& label) { return label.empty() || label == "_" || label == "sil" || label == "SIL"; }

// Drops segments of classes the model never saw; records them.
std::vector<core::Segment> SeenSegments(const Model& model, const std::vector<core::Segment>& segments,
                                        std::vector<std::string>* unseen) {
  std::vector<core::Segment> kept;
  for (const auto& s : segments) {
    if (model.ClassFitted(s.viseme)) {
      kept.push_back(s);
    } else if (unseen) {
      const std::string& name = model.visemes[static_cast<std::size_t>(s.viseme)];
      if (std::find(unseen->begin(), unseen->end(), name) == unseen->end()) unseen->push_back(name);
    }
  }
  return kept;
}

// Runs `job(order[i])` for every i, on up to `threads` threads of the shared pool, in that order.
template <typename Job>
void RunInParallel(int threads, const std::vector<int>& order, const Job& job) {
  core::ParallelFor(order.size(), threads, [&](std::size_t i) { job(order[i]); });
}

// Long syntheses use every core; short ones are not worth a thread.
int ThreadsFor(Eigen::Index work, int jobs) {
  return work < 20000 ? 1 : std::clamp(core::HardwareThreads(), 1, jobs);
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// CPU seconds of every thread of the process (the stages' *_cpu fields).
double ProcessCpuSeconds() {
  timespec now{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

Eigen::MatrixXd EvaluateComponents(const Model& model, const UtterancePlan& plan, SynthesisStageSeconds* seconds = nullptr) {
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = ProcessCpuSeconds();
  const auto times = static_cast<Eigen::Index>(plan.rows.size());
  const int count = model.pca.count();
  const int threads = ThreadsFor(times * count, count);
  Eigen::MatrixXd scores(times, count);
  core::AdviseHugePagesFor(scores, threads);
  if (plan.segments.empty()) {
    scores.setZero();  // nothing seen: the PCA mean
    return scores;
  }
  // Every element is written below (each time lies in some segment's run): no zero-fill first.
  // Components are independent: long utterances spread them over the cores (each column is
  // written by one thread, so the result does not depend on the thread count).
  std::vector<std::vector<Block>> blocks(static_cast<std::size_t>(count));
  std::vector<std::vector<const double*>> pointers(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) {
    blocks[static_cast<std::size_t>(k)] = BlocksOf(model.components[static_cast<std::size_t>(k)]);
    for (int v : plan.classes) pointers[static_cast<std::size_t>(k)].push_back(blocks[static_cast<std::size_t>(k)][static_cast<std::size_t>(v)].data());
  }
  std::vector<int> order(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) order[static_cast<std::size_t>(k)] = k;
  if (!plan.covered) {  // unordered segments: no pruning, every component costs the same
    RunInParallel(threads, order, [&](int k) {
      EvaluatePlan(plan, pointers[static_cast<std::size_t>(k)].data(), scores.col(k).data(), nullptr);
    });
    return scores;
  }
  // A component's work is the total length of its segments' runs, and one slow-decaying class
  // can make it a hundred times another's (an hour of labels: 400 terms per frame in one
  // component, 5 in others). So the runs are found first, each component's tiles are cut into
  // parts of about equal work, and the parts go to the cores biggest first: no core waits while
  // another finishes a big component. Every time is computed the same way whichever part holds
  // it, so the result does not depend on the thread count.
  // With the AVX2 kernel each tile's terms are built right before it is evaluated (synthesis_
  // tiles.h: no list of the whole utterance per component, so no fresh megabytes to fault in);
  // elsewhere TilesOf's lists. Both give the same bits.
  const bool by_range = TileRangesAvailable(plan);
  // The ranged path keeps every component's runs in one buffer advised for huge pages
  // (synthesis_tiles.h, RunView), allocated without a fill: each run is written before it is read.
  const std::size_t n = plan.segments.size();
  std::unique_ptr<std::int64_t[]> run_storage;
  if (by_range) {
    run_storage.reset(new std::int64_t[2 * n * static_cast<std::size_t>(count)]);
    core::AdviseHugePages(run_storage.get(), 2 * n * static_cast<std::size_t>(count) * sizeof(std::int64_t), threads);
  }
  std::vector<ValueRuns> runs(static_cast<std::size_t>(count));
  std::vector<RunView> views(static_cast<std::size_t>(count));
  std::vector<std::int64_t> totals(static_cast<std::size_t>(count));
  std::vector<ValueTiles> tiles(static_cast<std::size_t>(count));
  std::vector<TileIndex> indexes(static_cast<std::size_t>(count));
  RunInParallel(threads, order, [&](int k) {
    const auto c = static_cast<std::size_t>(k);
    if (by_range) {  // float plans: the closed-form reach of synthesis_reach.h
      std::int64_t* first = run_storage.get() + 2 * n * c;
      totals[c] = SynthesisRunsInto(plan, pointers[c].data(), first, first + n);
      views[c] = RunView(first, first + n, n);
      indexes[c] = IndexTiles(plan, views[c]);
      return;
    }
    // Synthesis without AVX2 finds the same runs by SynthesisRuns; training's held-out evaluation
    // keeps ReachedRuns' exact scan.
    runs[c] = plan.single_precision ? SynthesisRuns(plan, pointers[c].data()) : ReachedRuns(plan, pointers[c].data());
    totals[c] = runs[c].total;
    tiles[c] = TilesOf(plan, pointers[c].data(), runs[c]);
    indexes[c].work = tiles[c].tile_work;
  });
  struct Part {
    int component;
    std::size_t first_tile, end_tile;
    std::int64_t work;
  };
  std::int64_t total = 0;
  for (const std::int64_t t : totals) total += t;
  // Parts of ~1/16 of a core's share: fine enough to balance, coarse enough that a part's
  // setup is nothing against its work.
  const std::int64_t part_work = std::max<std::int64_t>(1, total / (16 * threads));
  std::vector<Part> parts;
  for (int k = 0; k < count; ++k) {
    const std::vector<std::int64_t>& tile_work = indexes[static_cast<std::size_t>(k)].work;
    Part part{k, 0, 0, 0};
    for (std::size_t tile = 0; tile < tile_work.size(); ++tile) {
      part.work += tile_work[tile] + kValueTileTimes;  // a tile's own cost beyond its terms
      part.end_tile = tile + 1;
      if (part.work >= part_work || part.end_tile == tile_work.size()) {
        parts.push_back(part);
        part = {k, part.end_tile, part.end_tile, 0};
      }
    }
  }
  std::stable_sort(parts.begin(), parts.end(), [](const Part& a, const Part& b) { return a.work > b.work; });
  const auto evaluate_start = std::chrono::steady_clock::now();
  const double evaluate_cpu_start = ProcessCpuSeconds();
  if (seconds) {
    seconds->bounds = std::chrono::duration<double>(evaluate_start - start).count();
    seconds->bounds_cpu = evaluate_cpu_start - cpu_start;
  }
  core::ParallelFor(parts.size(), threads, [&](std::size_t p) {
    const Part& part = parts[p];
    const auto c = static_cast<std::size_t>(part.component);
    if (by_range)
      EvaluateTileRange(plan, pointers[c].data(), views[c], indexes[c], part.first_tile, part.end_tile,
                        scores.col(part.component).data());
    else
      EvaluateTiles(plan, runs[c], tiles[c], part.first_tile, part.end_tile, scores.col(part.component).data());
  });
  if (seconds) {
    seconds->evaluate = SecondsSince(evaluate_start);
    seconds->evaluate_cpu = ProcessCpuSeconds() - evaluate_cpu_start;
  }
  return scores;
}

// Scores → FAPs, by blocks of rows on the cores (a serial product was a tenth of a synthesis).
// Each block's product goes into a small buffer that stays in cache and then into place with the
// mean added: the FAPs (65 MB an hour) are written once, where a product straight into them was
// zero-filled, accumulated and then swept again for the mean.
Eigen::MatrixXd ReconstructFaps(const Pca& pca, const Eigen::MatrixXd& scores) {
  const int threads = ThreadsFor(scores.rows() * scores.cols(), 8);
  if (threads == 1) return pca.Reconstruct(scores);
  Eigen::MatrixXd faps(scores.rows(), pca.mean.size());
  core::AdviseHugePagesFor(faps, threads);
  constexpr Eigen::Index kRows = 256;  // 256 × 38 doubles: 78 KB
  const Eigen::Index blocks = (scores.rows() + kRows - 1) / kRows;
  std::vector<int> parts(static_cast<std::size_t>(threads));
  for (int p = 0; p < threads; ++p) parts[static_cast<std::size_t>(p)] = p;
  if (avx2::Available()) {  // FMA over four doubles; Eigen's own product here is SSE2 (the portable build)
    RunInParallel(threads, parts, [&](int p) {
      const Eigen::Index first = scores.rows() * p / threads, end = scores.rows() * (p + 1) / threads;
      avx2::MultiplyRows({scores.data() + first, scores.outerStride(), pca.components.data(), pca.mean.data(),
                          static_cast<int>(pca.components.rows()), static_cast<int>(pca.components.cols()), end - first,
                          faps.data() + first, faps.outerStride()});
    });
    return faps;
  }
  RunInParallel(threads, parts, [&](int p) {
    Eigen::MatrixXd block(kRows, pca.mean.size());
    for (Eigen::Index b = blocks * p / threads; b < blocks * (p + 1) / threads; ++b) {
      const Eigen::Index first = b * kRows, rows = std::min(kRows, scores.rows() - first);
      auto part = block.topRows(rows);
      part.noalias() = scores.middleRows(first, rows) * pca.components;
      faps.middleRows(first, rows) = part.rowwise() + pca.mean.transpose();
    }
  });
  return faps;
}

}  // namespace

Eigen::MatrixXd PredictScores(const Model& model, const UtterancePlan& plan) {
  for (int v : plan.classes)
    if (!model.ClassFitted(v)) {
      const UtterancePlan seen = UtterancePlan::Make(SeenSegments(model, plan.segments, nullptr), plan.rows, model.fps);
      return EvaluateComponents(model, seen);
    }
  return EvaluateComponents(model, plan);
}

SynthesisResult Synthesize(const Model& model, const std::vector<core::Segment>& segments, std::int64_t frames) {
  if (frames < 1) throw Error("synthesis needs at least one frame");
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = ProcessCpuSeconds();
  core::CheckSegments(segments, model.class_count());
  SynthesisResult result;
  const std::vector<core::Segment> prepared = model.Prepare(segments);
  std::vector<std::int64_t> rows(static_cast<std::size_t>(frames));
  for (std::int64_t f = 0; f < frames; ++f) rows[static_cast<std::size_t>(f)] = f;
  UtterancePlan plan = UtterancePlan::Make(SeenSegments(model, prepared, &result.unseen), std::move(rows), model.fps);
  plan.negligible_log_weight = kSynthesisLogWeight;
  plan.single_precision = true;
  result.seconds.plan = SecondsSince(start);
  result.seconds.plan_cpu = ProcessCpuSeconds() - cpu_start;
  result.scores = EvaluateComponents(model, plan, &result.seconds);
  const auto faps_start = std::chrono::steady_clock::now();
  const double faps_cpu_start = ProcessCpuSeconds();
  result.faps = ReconstructFaps(model.pca, result.scores);
  result.seconds.faps = SecondsSince(faps_start);
  result.seconds.faps_cpu = ProcessCpuSeconds() - faps_cpu_start;
  result.faps_from_scores = true;
  return result;
}

std::vector<core::Segment> SegmentsFromTier(const Model& model, const core::LabelTier& tier, const core::VisemeMap& map,
                                            core::PhoneSet phone_set) {
  if (tier.kind != core::TierKind::kInterval || tier.intervals.empty())
    throw Error("label tier \"" + tier.name + "\" has no intervals to synthesise from");
  const int silence = 0;  // corpora and models list silence first
  bool all_classes = true;
  for (const auto& interval : tier.intervals)
    if (!IsSilence(interval.label) && model.ClassIndex(interval.label) < 0) all_classes = false;
  std::vector<core::Segment> segments;
  std::set<std::string> unknown;
  for (const auto& interval : tier.intervals) {
    int v = silence;
    if (!IsSilence(interval.label)) {
      if (all_classes) {
        v = model.ClassIndex(interval.label);
      } else if (const auto c = map.Lookup(phone_set, interval.label)) {
        v = model.ClassIndex(map.class_name(*c));
        if (v < 0) unknown.insert(interval.label + " (class " + map.class_name(*c) + " not in the model)");
      } else {
        unknown.insert(interval.label);
      }
    }
    segments.push_back({interval.start_s, interval.end_s, std::max(v, 0)});
  }
  if (!unknown.empty()) {
    std::string list;
    for (const auto& u : unknown) list += (list.empty() ? "" : ", ") + u;
    throw Error("label tier \"" + tier.name + "\": no viseme class for " + list + " (phone set " +
                core::ToString(phone_set) + "; pick another with --phone-set, or label with viseme class names)");
  }
  return segments;
}

const core::LabelTier& SpeechTier(const core::Annotation& labels, const std::string& source) {
  if (const auto* t = labels.FindTier("visemes")) return *t;
  if (const auto* t = labels.FindTier("phones")) return *t;
  const core::LabelTier* only = nullptr;
  int interval_tiers = 0;
  for (const auto& t : labels.tiers) {
    if (t.kind != core::TierKind::kInterval) continue;
    ++interval_tiers;
    if (t.name.size() > 9 && t.name.ends_with(" - phones")) return t;
    only = &t;
  }
  if (interval_tiers == 1) return *only;
  std::string names;
  for (const auto& t : labels.tiers) names += (names.empty() ? "" : ", ") + ("\"" + t.name + "\"");
  throw Error(source + ": no tier to synthesise from (wanted \"visemes\", \"phones\" or \"<speaker> - phones\"; found " +
              (names.empty() ? "none" : names) + ")");
}

SpokenSequence SpeakText(const Model& model, const std::string& text, const core::SpeechOptions& speech,
                         const core::VisemeMap& map, double lead_s) {
  if (!(lead_s >= 0)) throw Error("lead silence must be >= 0 s");
  core::EspeakFrontEnd espeak;
  SpokenSequence out;
  out.speech = espeak.Speak(text, speech);
  out.lead_s = lead_s;
  const double end_s = 2 * lead_s + out.speech.duration_s();
  out.frames = std::max<std::int64_t>(1, std::llround(end_s * model.fps));
  core::LabelTier phones{"phones", core::TierKind::kInterval, 0.0, end_s, {}, {}};
  core::LabelTier words{"words", core::TierKind::kInterval, 0.0, end_s, {}, {}};
  if (lead_s > 0) phones.intervals.push_back({0.0, lead_s, ""});
  for (const auto& p : out.speech.phones) phones.intervals.push_back({lead_s + p.start_s, lead_s + p.end_s, p.phone});
  if (lead_s > 0) phones.intervals.push_back({lead_s + out.speech.duration_s(), end_s, ""});
  double cursor = 0.0;
  for (const auto& w : out.speech.words) {
    if (lead_s + w.start_s > cursor) words.intervals.push_back({cursor, lead_s + w.start_s, ""});
    words.intervals.push_back({lead_s + w.start_s, lead_s + w.end_s, w.label});
    cursor = lead_s + w.end_s;
  }
  if (cursor < end_s) words.intervals.push_back({cursor, end_s, ""});
  out.segments = SegmentsFromTier(model, phones, map, core::PhoneSet::kEspeakSwedish);
  core::LabelTier visemes = phones;
  visemes.name = "visemes";
  for (std::size_t i = 0; i < visemes.intervals.size(); ++i)
    visemes.intervals[i].label = model.visemes[static_cast<std::size_t>(out.segments[i].viseme)];
  out.labels = {0.0, end_s, {words, phones, visemes}};
  return out;
}

Eigen::MatrixXd BlendFaps(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double weight) {
  if (a.rows() != b.rows() || a.cols() != b.cols())
    throw Error("emotion blend: the two syntheses differ in size (" + std::to_string(a.rows()) + " vs " +
                std::to_string(b.rows()) + " frames); both models need the same frame rate");
  if (!(weight >= 0 && weight <= 1)) throw Error("emotion blend weight must be in [0, 1]");
  return (1 - weight) * a + weight * b;
}

SynthesisResult SynthesizeBlended(const Model& model, const Model& other, double weight,
                                  const std::vector<core::Segment>& segments, std::int64_t frames) {
  if (other.visemes != model.visemes || other.fps != model.fps)
    throw Error("emotion blend: the " + other.emotion + " model has other viseme classes or frame rate than the " +
                model.emotion + " model; blend models trained on the same corpus");
  if (!(weight >= 0 && weight <= 1)) throw Error("emotion blend weight must be in [0, 1]");
  SynthesisResult result = Synthesize(model, segments, frames);
  const SynthesisResult second = Synthesize(other, segments, frames);
  result.faps = BlendFaps(result.faps, second.faps, weight);
  result.faps_from_scores = false;  // the FAPs are no longer one model's scores
  for (const std::string& name : second.unseen)
    if (std::find(result.unseen.begin(), result.unseen.end(), name) == result.unseen.end()) result.unseen.push_back(name);
  return result;
}

std::string BlendName(const Model& model, const Model& other) { return model.emotion + "+" + other.emotion; }

namespace {

core::FapMap MarkerMapOf(const Model& model) {
  if (!model.fap_map) throw Error("the model has no FAP map (train it from a corpus with /fap_map) — cannot make markers");
  if (!model.fapu) throw Error("the model has no FAPU — cannot turn FAPs into millimetres");
  return model.fap_map->ToFapMap(*model.fapu);
}

}  // namespace

core::PointMatrix FapsToMarkers(const Model& model, const Eigen::MatrixXd& faps) {
  core::PointMatrix markers;
  MarkerMapOf(model).ToMarkerFrames(faps, markers);
  return markers;
}

core::PointMatrix FapsToMarkers(const Model& model, const SynthesisResult& result) {
  if (!result.faps_from_scores) return FapsToMarkers(model, result.faps);
  core::PointMatrix markers;
  MarkerMapOf(model).ToMarkerFramesFromScores(result.scores, model.pca.components, model.pca.mean, markers);
  return markers;
}

}  // namespace facecap::train
