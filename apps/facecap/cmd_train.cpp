// facecap train CORPUS --out DIR: one model per emotion (PCA + Cohen-Massaro per component),
// written as DIR/<emotion>.json (docs/model-format.md), with a live line per emotion.
#include <chrono>
#include <cstdio>
#include <map>

#include "apps/facecap/cli_common.h"
#include "apps/facecap/option_flags.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/output_paths.h"
#include "prep/corpus_reader.h"
#include "training/train_option_table.h"
#include "training/trainer.h"

namespace facecap::cli {
namespace {

struct TrainArgs {
  std::string corpus, out, report;
  bool quiet = false, force = false;
  // Every training option, from train::TrainOptionTable(): defaults are the library's.
  OptionFlags options;
};

// Live status: per emotion, how many components are done and the latest errors.
class TrainStatus {
 public:
  explicit TrainStatus(bool quiet) : quiet_(quiet) {}
  void operator()(const train::TrainEvent& e) {
    auto& s = state_[e.emotion];
    s.components = e.components;
    if (e.finished) {
      ++s.done;
      s.heldout_sum += e.record.heldout_rmse;
    }
    s.iteration = e.record.iteration;
    s.train = e.record.train_rmse;
    s.heldout = e.record.heldout_rmse;
    if (quiet_) return;
    if (s.done == s.components) {
      std::fprintf(stderr, "\rtrain %-9s %d components done, mean kept held-out RMSE %.3f (score units)%12s\n",
                   e.emotion.c_str(), s.components, s.heldout_sum / s.components, "");
      return;
    }
    // The live line is redrawn at most 10 times a second (fits report every iteration).
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    std::fprintf(stderr, "\rtrain %-9s %2d/%d components done  iteration %3d  train %8.3f  held-out %8.3f   ",
                 e.emotion.c_str(), s.done, s.components, s.iteration, s.train, s.heldout);
  }

 private:
  struct State {
    int components = 0, done = 0, iteration = 0;
    double train = 0, heldout = 0, heldout_sum = 0;
  };
  bool quiet_;
  std::map<std::string, State> state_;
  std::chrono::steady_clock::time_point last_{};
};

void Run(const TrainArgs& args) {
  const train::TrainOptions options = args.options.Resolve(train::TrainOptionTable(), train::TrainOptions{});
  io::CheckOutputFolder(args.out, {"--out", {args.corpus}, args.force});
  if (!args.report.empty()) io::CheckOutputFile(args.report, {"--report", {args.corpus}, args.force});
  const prep::Corpus corpus = prep::ReadCorpus(args.corpus);
  TrainStatus status(args.quiet);
  const auto models = train::TrainModels(corpus, options, [&](const train::TrainEvent& e) { status(e); });
  std::filesystem::create_directories(args.out);
  std::printf("%-9s %5s %6s %9s %9s %11s %11s %8s\n", "emotion", "K", "var%", "train", "frames", "train FAPU",
              "valid FAPU", "iters");
  for (const auto& model : models) {
    const auto path = std::filesystem::path(args.out) / (model.emotion + ".json");
    train::SaveModel(model, path);
    int iterations = 0;
    for (const auto& c : model.components) iterations += c.iterations;
    std::printf("%-9s %5d %6.2f %9zu %9lld %11.3f %11.3f %8d\n", model.emotion.c_str(), model.pca.count(),
                100 * model.pca.KeptVarianceRatio(), model.training.train_utterances.size(),
                static_cast<long long>(model.training.train_frames), model.training.train_rmse_fapu,
                model.training.validation_rmse_fapu, iterations);
  }
  std::printf("%zu models in %s, trained in %.2f s\n", models.size(), args.out.c_str(),
              models.empty() ? 0.0 : models.front().training.seconds);
  if (!args.report.empty()) {
    // The options used (every row of the table) and what came of them, per emotion.
    nlohmann::json report = {{"corpus", args.corpus}, {"out", args.out},
                             {"options", train::TrainOptionTable().ToJson(options)}};
    report["models"] = nlohmann::json::array();
    for (const auto& model : models)
      report["models"].push_back({{"emotion", model.emotion}, {"components", model.pca.count()},
                                  {"train_rmse_fapu", model.training.train_rmse_fapu},
                                  {"validation_rmse_fapu", model.training.validation_rmse_fapu},
                                  {"file", (std::filesystem::path(args.out) / (model.emotion + ".json")).string()}});
    io::WriteFileAtomically(args.report, report.dump(2) + "\n");
  }
}

}  // namespace

void AddTrainCommand(CLI::App& app) {
  auto* command = app.add_subcommand("train", "Train one visual-speech model per emotion from a corpus.h5");
  auto args = std::make_shared<TrainArgs>();
  command->add_option("CORPUS", args->corpus, "corpus.h5 from facecap prep")->required()->check(CLI::ExistingFile);
  command->add_option("--out", args->out, "Folder for the models (<emotion>.json)")->required();
  command->add_option("--report", args->report, "Write the options used and each model's errors as JSON");
  args->options.Add(command, train::TrainOptionTable(), "Training");
  args->options.AddConfig(command, "training");
  command->add_flag("--quiet", args->quiet, "No progress lines");
  AddForceFlag(command, args->force);
  command->callback([args] { Run(*args); });
}

}  // namespace facecap::cli
