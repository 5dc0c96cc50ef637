// facecap synth --model FILE (--labels FILE | --text TEXT) --out OUT.fap: expressive FAP
// trajectories for a time-aligned phone/viseme sequence or for Swedish text (through espeak-ng),
// with optional CSV, markers (C3D/TRC/TSV by extension), audio and labels, and emotion blending.
#include <cmath>
#include <cstdio>
#include <optional>

#include "apps/facecap/cli_common.h"
#include "core/error.h"
#include "core/io/output_paths.h"
#include "core/io/registry.h"
#include "core/options.h"
#include "core/speech/viseme_map.h"
#include "training/synthesis.h"
#include "training/synthesis_output.h"

namespace facecap::cli {
namespace {

struct SynthArgs {
  std::string model, labels, text, out, csv, markers, audio, labels_out, blend_model, phone_set = "espeak-sv";
  double blend = 0.5, lead_s = 0.3;
  bool force = false;
};

// Every file synth writes, checked before any work: never onto an input, never over an existing
// file without --force.
void CheckOutputs(const SynthArgs& args) {
  std::vector<std::filesystem::path> inputs = {args.model};
  if (!args.labels.empty()) inputs.emplace_back(args.labels);
  if (!args.blend_model.empty()) inputs.emplace_back(args.blend_model);
  const std::pair<const char*, const std::string*> outputs[] = {
      {"--out", &args.out}, {"--csv", &args.csv}, {"--markers", &args.markers}, {"--audio", &args.audio},
      {"--labels-out", &args.labels_out}};
  std::vector<std::filesystem::path> seen;
  for (const auto& [option, path] : outputs) {
    if (path->empty()) continue;
    io::CheckOutputFile(*path, {option, inputs, args.force});
    for (const auto& earlier : seen)
      if (std::filesystem::absolute(earlier).lexically_normal() == std::filesystem::absolute(*path).lexically_normal())
        throw OptionsError(std::string(option) + " " + *path + ": is also another output of this command");
    seen.emplace_back(*path);
  }
}

void Run(const SynthArgs& args) {
  if (args.labels.empty() == args.text.empty()) throw Error("synth: give exactly one of --labels FILE or --text TEXT");
  CheckOutputs(args);
  const train::Model model = train::LoadModel(args.model);
  std::optional<train::Model> other;
  if (!args.blend_model.empty()) other = train::LoadModel(args.blend_model);
  train::SynthesisRequest request;
  request.model = &model;
  request.blend_with = other ? &*other : nullptr;
  request.blend_weight = args.blend;
  request.text = args.text;
  request.lead_s = args.lead_s;
  if (!args.labels.empty()) {
    const auto set = core::ParsePhoneSet(args.phone_set);
    if (!set) throw Error("synth: unknown --phone-set \"" + args.phone_set + "\" (espeak-sv, sampa-sv, ipa, arpabet)");
    train::SetSegmentsFromLabels(request, args.labels, *set);
  }
  const train::SynthesisRun run = train::RunSynthesis(request);
  for (const auto& name : run.result.unseen)
    std::fprintf(stderr, "facecap: warning: viseme %s was never seen in training; its segments are bridged by their "
                         "neighbours (docs/model.md)\n", name.c_str());
  if ((!args.audio.empty() || !args.labels_out.empty()) && !run.spoken)
    throw Error("synth: --audio and --labels-out need --text (label files carry no audio)");
  // The .fap is named after the file, as it always was.
  train::SynthesisRun named = run;
  named.name = std::filesystem::path(args.out).stem().string();
  train::WriteSynthesisFiles(model, named, {args.out, args.csv, args.markers, args.audio, args.labels_out});
  std::printf("synthesised %lld frames (%.2f s at %g Hz) with %s → %s\n", static_cast<long long>(run.frames),
              static_cast<double>(run.frames) / model.fps, model.fps, run.name.c_str(), args.out.c_str());
}

}  // namespace

void AddSynthCommand(CLI::App& app) {
  auto* command = app.add_subcommand("synth", "Synthesise expressive FAP trajectories with a trained model");
  auto args = std::make_shared<SynthArgs>();
  command->add_option("--model", args->model, "Model file (facecap train)")->required()->check(CLI::ExistingFile);
  auto* labels = command->add_option("--labels", args->labels, "Time-aligned labels (TextGrid, HTK, JSON, BAS)")
                     ->check(CLI::ExistingFile);
  command->add_option("--text", args->text, "Swedish text, spoken by espeak-ng")->excludes(labels);
  command->add_option("--out", args->out, "MPEG-4 .fap file to write")->required();
  command->add_option("--csv", args->csv, "Also write the FAPs as CSV");
  command->add_option("--markers", args->markers, "Also write marker trajectories (.c3d, .trc or .tsv)");
  command->add_option("--audio", args->audio, "With --text: write the speech (.wav or .flac)");
  command->add_option("--labels-out", args->labels_out, "With --text: write words/phones/visemes (.TextGrid …)");
  command->add_option("--blend-model", args->blend_model, "Second model to blend with (emotion blending)")
      ->check(CLI::ExistingFile);
  command->add_option("--blend", args->blend, "Weight of the second model, 0..1")->capture_default_str()->check(CLI::Range(0.0, 1.0));
  command->add_option("--phone-set", args->phone_set, "Phone set of --labels: espeak-sv, sampa-sv, ipa, arpabet")
      ->capture_default_str();
  command->add_option("--lead", args->lead_s, "With --text: seconds of silence before and after (0..60)")
      ->capture_default_str();
  AddForceFlag(command, args->force);
  command->callback([args] { Run(*args); });
}

}  // namespace facecap::cli
