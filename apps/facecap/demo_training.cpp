#include "apps/facecap/demo_training.h"

#include <cmath>
#include <cstdio>

#include "apps/facecap/cli_common.h"
#include "apps/facecap/demo_render.h"
#include "core/speech/viseme_map.h"
#include "prep/corpus_reader.h"
#include "prep/pipeline.h"
#include "training/evaluation.h"
#include "training/report.h"
#include "training/synthesis_output.h"
#include "training/trainer.h"

namespace facecap::cli {
namespace {

// Not one of data/prompts/sv_sentences.tsv: the models have never seen it.
constexpr const char* kNewSentence = "Min moster bakade en stor tårta till hela familjen i lördags.";

}  // namespace

int RunTrainingDemo(const std::filesystem::path& demo_dir, const std::filesystem::path& session, int step) {
  // Prep the whole simulated session (7 emotions) into the training corpus.
  std::printf("%d. prep the simulated session (all emotions) → %s\n", step, (session / "corpus.h5").c_str());
  JobControl prep_job;
  prep_job.progress = ProgressPrinter("   prep");
  prep::PrepOptions prep_options;
  prep_options.export_split.test_sentences_per_emotion = 4;  // of the demo's 20: 16 to train (and stop on), 4 to test
  const prep::PrepReport prepared = prep::RunPrep(session, prep_options, prep_job);
  EndProgressLine();
  int ok = 0;
  for (const auto& take : prepared.takes) ok += take.ok ? 1 : 0;
  std::printf("   %d of %zu takes prepared in %.2f s\n\n", ok, prepared.takes.size(), prepared.seconds);
  if (ok != static_cast<int>(prepared.takes.size())) return 1;

  // Train.
  const std::filesystem::path models_dir = demo_dir / "models";
  std::printf("%d. train: per emotion PCA + Cohen-Massaro per component (Ceres, early stopping) → %s\n", step + 1,
              models_dir.c_str());
  const prep::Corpus corpus = prep::ReadCorpus(session / "corpus.h5");
  JobControl train_job;
  train_job.progress = ProgressPrinter("   train");
  const auto models = train::TrainModels(corpus, {}, {}, &train_job);
  EndProgressLine();
  std::filesystem::create_directories(models_dir);
  for (const auto& model : models) {
    train::SaveModel(model, models_dir / (model.emotion + ".json"));
    std::printf("   %-9s K %d (%.1f %% of variance), %zu fit + %zu validation sentences, validation RMSE %.2f FAPU\n",
                model.emotion.c_str(), model.pca.count(), 100 * model.pca.KeptVarianceRatio(),
                model.training.train_utterances.size(), model.training.validation_utterances.size(),
                model.training.validation_rmse_fapu);
  }
  std::printf("   trained in %.2f s\n\n", models.empty() ? 0.0 : models.front().training.seconds);

  // Synthesise a new sentence in every emotion.
  const std::filesystem::path synth_dir = demo_dir / "synth";
  std::filesystem::create_directories(synth_dir);
  std::printf("%d. synthesise \"%s\" in every emotion → %s/\n", step + 2, kNewSentence, synth_dir.c_str());
  const core::VisemeMap map = core::VisemeMap::Default();
  int bad = 0;
  for (const auto& model : models) {
    train::SynthesisRequest request;
    request.model = &model;
    request.text = kNewSentence;
    request.visemes = map;
    const train::SynthesisRun run = train::RunSynthesis(request);
    const train::SynthesisResult& result = run.result;
    const bool finite = result.faps.allFinite();
    bad += finite ? 0 : 1;
    train::WriteSynthesisFiles(model, run, train::SynthesisFiles::AllIn(synth_dir, model.emotion, /*with_speech=*/true));
    const Eigen::Index jaw = 0;  // FAP 3, open_jaw
    std::printf("   %-9s %lld frames, open_jaw range %6.1f … %6.1f FAPU, files %s.{fap,c3d,wav,TextGrid}%s\n",
                model.emotion.c_str(), static_cast<long long>(result.faps.rows()), result.faps.col(jaw).minCoeff(),
                result.faps.col(jaw).maxCoeff(), model.emotion.c_str(), finite ? "" : "  NOT FINITE");
  }
  std::printf("\n");

  // Evaluate.
  std::printf("%d. evaluate on the held-out test sentences against the baselines → %s\n", step + 3,
              (models_dir / "report" / "report.html").c_str());
  // A small corpus may miss a viseme in training that a test sentence has: use the documented
  // fallback (its segments are bridged by their neighbours) and say so.
  train::EvalOptions eval_options;
  eval_options.allow_unseen_visemes = true;
  const train::Evaluation evaluation = train::Evaluate(corpus, models, eval_options);
  train::WriteReport(evaluation, models, models_dir / "report");
  // Two gains over the better baseline: on the plain RMSE, and on the utterance-centred one that
  // leaves out each utterance's resting offset, which no label-driven method can predict
  // (docs/model.md §6).
  std::printf("   %-9s %12s %12s %12s %12s %10s %14s\n", "emotion", "model FAPU", "constant", "linear", "neutral model",
              "gain", "dynamic gain");
  for (const auto& e : evaluation.emotions) {
    const auto* neutral = e.Find("neutral-model");
    const auto* model = e.Find("cohen-massaro");
    const auto* constant = e.Find("piecewise-constant");
    const auto* linear = e.Find("linear");
    const double best_baseline = std::min(constant->rmse_fapu, linear->rmse_fapu);
    const double best_dynamic = std::min(constant->dynamic_rmse_fapu, linear->dynamic_rmse_fapu);
    std::printf("   %-9s %12.2f %12.2f %12.2f %12s %9.0f %% %13.0f %%\n", e.emotion.c_str(), model->rmse_fapu,
                constant->rmse_fapu, linear->rmse_fapu,
                neutral ? std::to_string(neutral->rmse_fapu).substr(0, 6).c_str() : "-",
                100 * (1 - model->rmse_fapu / best_baseline), 100 * (1 - model->dynamic_rmse_fapu / best_dynamic));
  }
  if (evaluation.recognition) {
    const auto& all = evaluation.recognition->checks.front();
    std::printf("   emotion recognisability of the syntheses: %.0f %% (recorded, leave-one-sentence-out: %.0f %%)\n",
                100 * all.synthesised.overall.rate, 100 * all.recorded.overall.rate);
  }
  std::printf("\n");
  if (bad != 0) return 1;

  // The talking head: the synthesised sentence on the face, in every emotion.
  std::vector<std::string> emotions;
  for (const auto& model : models) emotions.push_back(model.emotion);
  RenderDemoFaces(synth_dir, emotions, step + 4);
  return 0;
}

}  // namespace facecap::cli
