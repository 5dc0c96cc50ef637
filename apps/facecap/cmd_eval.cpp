// facecap eval --models DIR --corpus FILE: every model on its emotion's test sentences against
// the baselines, the emotion-recognisability check, plots and a self-contained report.html.
#include <cstdio>

#include "apps/facecap/cli_common.h"
#include "core/error.h"
#include "core/io/output_paths.h"
#include "training/evaluation.h"
#include "training/report.h"

namespace facecap::cli {
namespace {

struct EvalArgs {
  std::string models, corpus, report;
  bool json = false, allow_unseen = false, no_recognition = false, force = false;
};

std::vector<train::Model> LoadModels(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  std::vector<train::Model> models;
  for (const auto& f : files) models.push_back(train::LoadModel(f));
  if (models.empty()) throw Error(dir.string() + ": no model files (<emotion>.json from facecap train)");
  return models;
}

void PrintTable(const train::Evaluation& evaluation) {
  // "dynamic": the RMSE with each test utterance's mean error per FAP removed (docs/model.md).
  std::printf("%-9s %5s %-19s %10s %8s %9s %8s %10s %8s\n", "emotion", "tests", "method", "RMSE FAPU", "dynamic",
              "lip mm", "mean r", "vs model", "dynamic");
  const auto percent = [](double model, double base) {
    return std::to_string(static_cast<int>(std::lround(100 * (1 - model / base)))) + " %";
  };
  for (const auto& e : evaluation.emotions) {
    const double model_rmse = e.methods.front().rmse_fapu;
    const double model_dynamic = e.methods.front().dynamic_rmse_fapu;
    for (const auto& m : e.methods) {
      double r = 0;
      int n = 0;
      for (double c : m.component_correlation)
        if (std::isfinite(c)) r += c, ++n;
      const bool model = &m == &e.methods.front();
      const std::string gain = model ? "" : percent(model_rmse, m.rmse_fapu);
      const std::string dynamic_gain = model ? "" : percent(model_dynamic, m.dynamic_rmse_fapu);
      std::printf("%-9s %5d %-19s %10.3f %8.3f %9.3f %8.3f %10s %8s\n", e.emotion.c_str(), e.test_utterances,
                  m.method.c_str(), m.rmse_fapu, m.dynamic_rmse_fapu, m.lip_rmse_mm, n ? r / n : 0.0, gain.c_str(),
                  dynamic_gain.c_str());
    }
  }
  if (evaluation.recognition) {
    const auto& r = *evaluation.recognition;
    std::printf("\nemotion recognisability (features %s; syntheses speak the %s timing)\n", r.features.c_str(),
                r.timing == "neutral" ? "neutral recordings'" : "own emotion's");
    for (const auto& c : r.checks) {
      const std::string which = c.name == "paper4" ? "the paper's four (a four-way classifier)" : "all emotions";
      std::printf("\n%s", train::FormatTable(c.recorded, "recorded, " + which + ": leave-one-sentence-out over " +
                                                             std::to_string(c.recorded_sentences) + " sentences")
                              .c_str());
      std::printf("\n%s", train::FormatTable(c.synthesised, "synthesised, " + which + ": " +
                                                                std::to_string(c.synthesised_sentences) +
                                                                " held-out sentences per model")
                              .c_str());
    }
  }
}

void Run(const EvalArgs& args) {
  const std::filesystem::path report =
      args.report.empty() ? std::filesystem::path(args.models) / "report" : std::filesystem::path(args.report);
  io::CheckOutputFolder(report, {"--report", {args.corpus}, args.force});
  const auto models = LoadModels(args.models);
  const prep::Corpus corpus = prep::ReadCorpus(args.corpus);
  train::EvalOptions options;
  options.allow_unseen_visemes = args.allow_unseen;
  options.recognition = !args.no_recognition;
  const train::Evaluation evaluation = train::Evaluate(corpus, models, options);
  train::WriteReport(evaluation, models, report);
  if (args.json) {
    PrintJson(evaluation.ToJson());
    return;
  }
  PrintTable(evaluation);
  std::printf("report: %s\n", (report / "report.html").c_str());
}

}  // namespace

void AddEvalCommand(CLI::App& app) {
  auto* command = app.add_subcommand("eval", "Evaluate trained models on the corpus's test sentences against baselines");
  auto args = std::make_shared<EvalArgs>();
  command->add_option("--models", args->models, "Folder of model files (facecap train --out)")
      ->required()
      ->check(CLI::ExistingDirectory);
  command->add_option("--corpus", args->corpus, "corpus.h5")->required()->check(CLI::ExistingFile);
  command->add_option("--report", args->report, "Folder for report.html and the plots (default MODELS/report)");
  command->add_flag("--json", args->json, "Print the evaluation as JSON");
  command->add_flag("--allow-unseen", args->allow_unseen,
                    "Evaluate test sentences with visemes unseen in training (documented fallback)");
  command->add_flag("--no-recognition", args->no_recognition, "Skip the emotion-recognisability check");
  AddForceFlag(command, args->force);
  command->callback([args] { Run(*args); });
}

}  // namespace facecap::cli
