// facecap render: the talking head playing a .fap, as a video with its audio
//   facecap render --fap F.fap [--audio A.wav] --out V.mp4 [--size WxH] [--view front|three-quarter]
// or as a contact sheet of stills (rows: .fap files, columns: times), like the paper's Figure 2
//   facecap render --fap a.fap --fap b.fap --stills 1.2,2.0 --out grid.png
// Offscreen VTK: needs an X display (xvfb-run on a headless machine). docs/render.md.
#include <cstdio>
#include <memory>

#include "apps/facecap/cli_common.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/output_paths.h"
#include "face/face_model.h"
#include "render/render_jobs.h"

namespace facecap::cli {
namespace {

struct RenderArgs {
  std::vector<std::string> faps, labels;
  std::string audio, out, size, view = "front", stills, face;
  int audio_channel = 0, crf = 20;
  bool force = false;
};

// "640x480" → width, height.
void ParseSize(const std::string& text, render::RenderSettings& settings) {
  const auto x = text.find_first_of("xX");
  std::int64_t w = 0, h = 0;
  if (x == std::string::npos || !io::ParseInt64(text.substr(0, x), w) || !io::ParseInt64(text.substr(x + 1), h) || w <= 0 ||
      h <= 0 || w > 8192 || h > 8192)
    throw OptionsError("--size \"" + text + "\": expected WIDTHxHEIGHT in pixels, e.g. 640x480");
  settings.width = static_cast<int>(w);
  settings.height = static_cast<int>(h);
}

// "1.2,2.5" → seconds.
std::vector<double> ParseTimes(const std::string& text) {
  std::vector<std::string_view> fields;
  io::SplitInto(text, ',', fields);
  std::vector<double> times;
  for (std::string_view field : fields) {
    double t = 0;
    if (!io::ParseDouble(io::Trim(field), t) || !(t >= 0))
      throw OptionsError("--stills \"" + text + "\": \"" + std::string(field) + "\" is not a time in seconds >= 0");
    times.push_back(t);
  }
  return times;
}

void Run(const RenderArgs& args) {
  render::RenderSettings settings;
  const bool stills = !args.stills.empty();
  if (stills) {  // a cell of a contact sheet: a portrait, so rows of faces stay compact
    settings.width = 320;
    settings.height = 400;
  }
  if (!args.size.empty()) ParseSize(args.size, settings);
  if (!render::ViewFromString(args.view, settings.view))
    throw OptionsError("--view \"" + args.view + "\": expected front or three-quarter");
  std::vector<std::filesystem::path> inputs(args.faps.begin(), args.faps.end());
  if (!args.audio.empty()) inputs.emplace_back(args.audio);
  const std::filesystem::path face_dir = args.face.empty() ? face::ShippedFaceDir() : std::filesystem::path(args.face);
  inputs.push_back(face_dir);

  if (stills) {
    if (!args.audio.empty()) throw OptionsError("--audio: a contact sheet (--stills) has no sound; leave --audio out");
    render::ContactSheetJob job;
    job.faps.assign(args.faps.begin(), args.faps.end());
    job.labels = args.labels;
    job.times_s = ParseTimes(args.stills);
    job.out = args.out;
    job.render = settings;
    job.Check();
    io::CheckOutputFile(args.out, {"--out", inputs, args.force});
    const face::FaceModel model = face::LoadFaceModel(face_dir);
    const auto summary = render::RenderContactSheet(model, job, {ProgressPrinter("render"), {}});
    EndProgressLine();
    std::printf("rendered %d × %d stills (%s view, %d×%d each) → %s (%d×%d)\n", summary.rows, summary.columns,
                args.view.c_str(), settings.width, settings.height, args.out.c_str(), summary.width, summary.height);
    return;
  }

  if (args.faps.size() != 1)
    throw OptionsError("--fap: a video plays one .fap file (" + std::to_string(args.faps.size()) +
                       " given); several are for a contact sheet with --stills");
  if (!args.labels.empty()) throw OptionsError("--label names the rows of a contact sheet (--stills); a video has none");
  render::FapVideoJob job;
  job.fap = args.faps.front();
  job.audio = args.audio;
  job.audio_channel = args.audio_channel;
  job.out = args.out;
  job.render = settings;
  job.crf = args.crf;
  job.Check();
  io::CheckOutputFile(args.out, {"--out", inputs, args.force});
  const face::FaceModel model = face::LoadFaceModel(face_dir);
  const auto summary = render::RenderFapVideo(model, job, {ProgressPrinter("render"), {}});
  EndProgressLine();
  if (!summary.note.empty()) std::fprintf(stderr, "facecap: warning: %s\n", summary.note.c_str());
  std::printf("rendered %lld frames (%.2f s at %g fps, %s view, %d×%d, %s%s%s) → %s\n",
              static_cast<long long>(summary.video.frames), summary.video.duration_s, summary.video.duration_s > 0 ?
              static_cast<double>(summary.video.frames) / summary.video.duration_s : 0.0, args.view.c_str(),
              settings.width, settings.height, summary.video.video_codec.c_str(),
              summary.video.audio_codec.empty() ? "" : " + ", summary.video.audio_codec.c_str(), args.out.c_str());
}

}  // namespace

void AddRenderCommand(CLI::App& app) {
  auto* command = app.add_subcommand(
      "render", "Play a .fap on the talking head: a video with its audio, or a contact sheet of stills (--stills)");
  auto args = std::make_shared<RenderArgs>();
  command->add_option("--fap", args->faps, "MPEG-4 .fap file (any encoder's); repeat for the rows of a contact sheet")
      ->required()
      ->check(CLI::ExistingFile);
  command->add_option("--audio", args->audio, "WAV or FLAC muxed into the video as AAC (cut or padded to the video's length)")
      ->check(CLI::ExistingFile);
  command->add_option("--audio-channel", args->audio_channel, "The audio channel that holds the speech (0-based)")
      ->capture_default_str();
  command->add_option("--out", args->out, "Video (.mp4, .mov, .mkv) or, with --stills, a contact sheet (.png)")->required();
  command->add_option("--size", args->size, "WIDTHxHEIGHT in pixels (default 640x480; a still's cell 320x400)");
  command->add_option("--view", args->view, "front or three-quarter")->capture_default_str();
  command->add_option("--stills", args->stills, "T1,T2,… in seconds: a contact sheet, one column per time");
  command->add_option("--label", args->labels, "A contact-sheet row's label, one per --fap (default: the file's stem)");
  command->add_option("--face", args->face, "A rigged face folder (rig.json + mesh; default: the shipped face)")
      ->check(CLI::ExistingDirectory);
  command->add_option("--crf", args->crf, "H.264 quality, 0..51 (lower is better)")->capture_default_str();
  AddForceFlag(command, args->force);
  command->callback([args] { Run(*args); });
}

}  // namespace facecap::cli
