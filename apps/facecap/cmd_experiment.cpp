// facecap experiment: the perceptual test of the talking head (the paper's §6, docs/experiment.md)
//   facecap experiment make --models DIR --sentences s001,s002 [--text "…"] --emotions happy,sad,… --out EXP
//                           [--answers …] [--repetitions N] [--no-replay] [--listeners K] [--seed N] [--size WxH]
//   facecap experiment analyse EXP [--json FILE]
// Listeners answer in facecap-listen EXP --listener L01 (the Qt window, built with the studio).
// `make` draws the face offscreen: it needs an X display (xvfb-run on a server).
#include <cstdio>
#include <memory>

#include "apps/facecap/cli_common.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/output_paths.h"
#include "experiment/analysis.h"
#include "experiment/experiment_design.h"
#ifdef FACECAP_HAVE_RENDER
#include "experiment/make_experiment.h"
#endif

namespace facecap::cli {
namespace {

namespace fs = std::filesystem;

struct MakeArgs {
  experiment::ExperimentDesign design;
  std::string models, corpus, session, out, size, face;
  std::uint64_t seed = 1;
  bool no_replay = false, force = false;
};

struct AnalyseArgs {
  std::string exp, json;
  bool force = false;
};

#ifdef FACECAP_HAVE_RENDER
void ParseSize(const std::string& text, experiment::ExperimentDesign& design) {
  const auto x = text.find_first_of("xX");
  std::int64_t w = 0, h = 0;
  if (x == std::string::npos || !io::ParseInt64(text.substr(0, x), w) || !io::ParseInt64(text.substr(x + 1), h))
    throw OptionsError("--size \"" + text + "\": expected WIDTHxHEIGHT in pixels, e.g. 640x480");
  design.width = static_cast<int>(w);
  design.height = static_cast<int>(h);
}

void RunMake(MakeArgs& args) {
  auto& design = args.design;
  design.models_dir = args.models;
  design.corpus = args.corpus;
  design.session = args.session;
  design.seed = args.seed;
  design.replay_allowed = !args.no_replay;
  if (!args.size.empty()) ParseSize(args.size, design);
  design.Check();
  std::vector<fs::path> inputs = {args.models};
  if (!args.corpus.empty()) inputs.emplace_back(args.corpus);
  if (!args.session.empty()) inputs.emplace_back(args.session);
  if (!args.face.empty()) inputs.emplace_back(args.face);
  io::CheckOutputFolder(args.out, {"--out", inputs, args.force});
  const auto made = experiment::MakeExperiment(design, args.out, args.face, {ProgressPrinter("experiment"), {}});
  EndProgressLine();
  double seconds = 0.0;
  for (const auto& s : made.stimuli) seconds += s.duration_s();
  std::printf("made %zu stimuli (%zu sentences × %zu emotions, %.1f s of video, %d×%d) and %zu listener orders of %zu trials → %s\n",
              made.stimuli.size(), made.sentences.size(), design.emotions.size(), seconds, design.width, design.height,
              made.listener_ids.size(), made.stimuli.size() * static_cast<std::size_t>(design.repetitions), args.out.c_str());
  if (made.objective)
    std::printf("objective classifier labels from %d recorded test utterances (%s)\n", made.objective->training_utterances,
                made.objective->classifier.c_str());
  else
    std::fprintf(stderr, "facecap: warning: no objective classifier labels: %s\n", made.objective_note.c_str());
}
#endif

void RunAnalyse(const AnalyseArgs& args) {
  if (!args.json.empty()) {
    std::vector<fs::path> inputs = {experiment::DesignPath(args.exp)};
    if (fs::is_directory(experiment::AnswersDir(args.exp)))
      for (const auto& entry : fs::directory_iterator(experiment::AnswersDir(args.exp))) inputs.push_back(entry.path());
    io::CheckOutputFile(args.json, {"--json", inputs, args.force});
  }
  const auto analysis = experiment::AnalyseExperiment(args.exp);
  std::fputs(experiment::FormatAnalysis(analysis).c_str(), stdout);
  if (!args.json.empty()) io::WriteFileAtomically(args.json, experiment::AnalysisToJson(analysis).dump(2) + "\n");
}

}  // namespace

void AddExperimentCommands(CLI::App& app) {
  auto* experiment = app.add_subcommand("experiment", "The perceptual test: make stimuli and orders, analyse listeners' answers");
  experiment->require_subcommand(1);
#ifdef FACECAP_HAVE_RENDER
  auto* make = experiment->add_subcommand(
      "make", "Synthesise each sentence in each emotion with its neutral audio, render the videos and the listeners' orders");
  auto margs = std::make_shared<MakeArgs>();
  make->add_option("--models", margs->models, "Folder of trained models, <emotion>.json (facecap train --out)")
      ->required()
      ->check(CLI::ExistingDirectory);
  make->add_option("--sentences", margs->design.sentences, "Sentence ids of the corpus (timing and audio: their neutral recording)")
      ->delimiter(',');
  make->add_option("--text", margs->design.texts, "A new Swedish sentence, spoken by espeak-ng's neutral voice (repeatable)");
  auto* emotions = make->add_option("--emotions", margs->design.emotions,
                                     "Emotions of the stimuli, one model each (default: the answer categories)")
                       ->delimiter(',');
  make->add_option("--answers", margs->design.answers, "The forced-choice categories")->delimiter(',')->capture_default_str();
  make->add_option("--repetitions", margs->design.repetitions, "Times each listener sees each stimulus")->capture_default_str();
  make->add_flag("--no-replay", margs->no_replay, "Listeners may not play a stimulus again");
  make->add_option("--listeners", margs->design.listeners, "Listener orders to make (L01, L02, …)")->capture_default_str();
  make->add_option("--seed", margs->seed, "Seed of the orders")->capture_default_str();
  make->add_option("--size", margs->size, "Video size WIDTHxHEIGHT (even), default 640x480");
  make->add_option("--corpus", margs->corpus, "Corpus (default: the one the models were trained on)")->check(CLI::ExistingFile);
  make->add_option("--session", margs->session, "Session folder of the corpus (default: the corpus's folder)")
      ->check(CLI::ExistingDirectory);
  make->add_option("--face", margs->face, "Rigged face folder (default: the shipped face)")->check(CLI::ExistingDirectory);
  make->add_option("--out", margs->out, "Experiment folder to write")->required();
  AddForceFlag(make, margs->force);
  make->callback([margs, emotions] {
    if (emotions->count() == 0) margs->design.emotions = margs->design.answers;
    RunMake(*margs);
  });
#endif
  auto* analyse = experiment->add_subcommand(
      "analyse", "Confusion matrix, recognition rates with 95 % intervals and tests against chance, listeners and classifier");
  auto aargs = std::make_shared<AnalyseArgs>();
  analyse->add_option("EXP", aargs->exp, "Experiment folder (facecap experiment make)")->required()->check(CLI::ExistingDirectory);
  analyse->add_option("--json", aargs->json, "Also write the tables as JSON");
  AddForceFlag(analyse, aargs->force);
  analyse->callback([aargs] { RunAnalyse(*aargs); });
}

}  // namespace facecap::cli
