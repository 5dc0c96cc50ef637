// facecap train CORPUS --out DIR: one model per emotion (PCA + Cohen-Massaro per component),
// written as DIR/<emotion>.json (docs/model-format.md), with a live line per emotion.
#include <chrono>
#include <cstdio>
#include <map>
#include <sstream>

#include "apps/facecap/cli_common.h"
#include "core/error.h"
#include "core/io/output_paths.h"
#include "prep/corpus_reader.h"
#include "training/trainer.h"

namespace facecap::cli {
namespace {

struct TrainArgs {
  std::string corpus, out, emotions;
  // Defaults are the library's (TrainOptions), described once.
  int components = train::PcaOptions{}.components, threads = 0, stride = train::TrainOptions{}.frame_stride;
  int max_iterations = train::FitOptions{}.max_iterations, patience = train::FitOptions{}.patience;
  double variance = 0.0;
  std::uint64_t seed = 1;
  bool quiet = false, force = false;
};

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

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
  train::TrainOptions options;
  options.pca.components = args.components;
  if (args.variance > 0) options.pca.variance = args.variance;
  options.emotions = SplitList(args.emotions);
  options.threads = args.threads;
  options.seed = args.seed;
  options.fit.max_iterations = args.max_iterations;
  options.fit.patience = args.patience;
  options.frame_stride = args.stride;
  options.Check();
  io::CheckOutputFolder(args.out, {"--out", {args.corpus}, args.force});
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
}

}  // namespace

void AddTrainCommand(CLI::App& app) {
  auto* command = app.add_subcommand("train", "Train one visual-speech model per emotion from a corpus.h5");
  auto args = std::make_shared<TrainArgs>();
  command->add_option("CORPUS", args->corpus, "corpus.h5 from facecap prep")->required()->check(CLI::ExistingFile);
  command->add_option("--out", args->out, "Folder for the models (<emotion>.json)")->required();
  command->add_option("--emotions", args->emotions, "Comma-separated emotions (default: all in the corpus)");
  auto* k = command->add_option("--components", args->components, "PCA components per emotion")->capture_default_str();
  command->add_option("--variance", args->variance, "Instead: the smallest K explaining this share, e.g. 0.99")
      ->excludes(k)
      ->check(CLI::Range(1e-9, 1.0));
  command->add_option("--threads", args->threads, "Worker threads (0 = all cores)")->capture_default_str();
  command->add_option("--max-iterations", args->max_iterations, "Solver iterations per component")->capture_default_str();
  command->add_option("--patience", args->patience, "Early stopping: iterations without a held-out improvement")
      ->capture_default_str();
  command->add_option("--frame-stride", args->stride, "Fit on every n-th training frame (faster; 1 = all)")
      ->capture_default_str();
  command->add_option("--seed", args->seed, "Seed of the validation split")->capture_default_str();
  command->add_flag("--quiet", args->quiet, "No progress lines");
  AddForceFlag(command, args->force);
  command->callback([args] { Run(*args); });
}

}  // namespace facecap::cli
