#include "render/render_jobs.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/fap_file.h"
#include "core/options.h"
#include "render/fap_playback.h"

namespace facecap::render {
namespace {

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

std::string Seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f s", s);
  return text;
}

// A .fap that can be played: frames and a frame rate.
core::FapSequence ReadPlayableFap(const std::filesystem::path& path) {
  core::FapSequence sequence = io::ReadFap(path);
  if (sequence.frame_count() == 0) throw FormatError(path.string(), {}, "at least one frame (the file has none)");
  if (!std::isfinite(sequence.fps) || sequence.fps < 1.0 || sequence.fps > 240.0)
    throw FormatError(path.string(), {}, "a frame rate of 1..240 fps in the header (found " + DescribeValue(sequence.fps) + ")");
  return sequence;
}

}  // namespace

void FapVideoJob::Check() const {
  const char* owner = "FapVideoJob";
  CheckOption(!fap.empty(), owner, "fap", fap.string(), "must name a .fap file");
  CheckOption(!out.empty() && IsVideoPath(out), owner, "out", out.string(), "must end in .mp4, .mov or .mkv");
  CheckOption(audio_channel >= 0, owner, "audio_channel", audio_channel, "must be >= 0");
  render.Check();
  CheckOption(render.width % 2 == 0 && render.height % 2 == 0, owner, "render.width×height",
              std::to_string(render.width) + "x" + std::to_string(render.height), "must be even for the video's 4:2:0 colour");
  CheckOption(crf >= 0 && crf <= 51, owner, "crf", crf, "must be 0..51");
}

FapVideoSummary RenderFapVideo(const face::FaceModel& model, const FapVideoJob& job, const JobControl& control) {
  job.Check();
  control.Report("read", 0.0);
  const FapPlayback playback(ReadPlayableFap(job.fap));
  FapVideoSummary summary;
  summary.fap_duration_s = playback.duration_s();

  VideoOptions video;
  video.width = job.render.width;
  video.height = job.render.height;
  video.fps = playback.fps();
  video.crf = job.crf;
  if (!job.audio.empty()) {
    const core::AudioTrack audio = io::ReadAudio(job.audio);
    if (job.audio_channel >= audio.channel_count())
      throw Error("audio " + job.audio.string() + " has " + std::to_string(audio.channel_count()) +
                  " channel(s); channel " + std::to_string(job.audio_channel) + " (0-based) was asked for");
    if (audio.frame_count() == 0) throw FormatError(job.audio.string(), {}, "audio samples (the file has none)");
    video.audio = audio.Channel(job.audio_channel);
    video.audio_rate_hz = audio.rate_hz;
    summary.audio_source_s = audio.duration_s();
    const double difference = summary.audio_source_s - summary.fap_duration_s;
    if (std::abs(difference) > 1.0)
      summary.note = "audio " + job.audio.string() + " lasts " + Seconds(summary.audio_source_s) + ", the FAPs " +
                     job.fap.string() + " " + Seconds(summary.fap_duration_s) + ": the sound was " +
                     (difference > 0 ? "cut" : "padded with silence") + " to the video's length";
  }

  control.Report("rig the face", 0.0);
  FaceRenderer renderer(model, job.render);
  VideoWriter writer(job.out, video);
  RgbImage image;
  const std::int64_t frames = playback.frame_count();
  for (std::int64_t f = 0; f < frames; ++f) {
    control.ThrowIfCancelled();
    control.Report("render", static_cast<double>(f) / static_cast<double>(frames));
    renderer.Render(playback.Frame(f), image);
    writer.Write(image);
  }
  control.Report("finish", 1.0);
  summary.video = writer.Finish();
  return summary;
}

void ContactSheetJob::Check() const {
  const char* owner = "ContactSheetJob";
  CheckOption(!faps.empty(), owner, "faps", faps.size(), "must name at least one .fap file");
  CheckOption(!times_s.empty(), owner, "times_s", times_s.size(), "must hold at least one time");
  CheckOption(labels.empty() || labels.size() == faps.size(), owner, "labels", labels.size(),
              "must be empty or one per .fap file (" + std::to_string(faps.size()) + ")");
  for (double t : times_s) CheckOption(std::isfinite(t) && t >= 0, owner, "times_s", t, "must be finite and >= 0 s");
  CheckOption(out.empty() || Lower(out.extension().string()) == ".png", owner, "out", out.string(), "must end in .png");
  render.Check();
}

RgbImage MakeContactSheet(const face::FaceModel& model, const ContactSheetJob& job, const JobControl& control) {
  job.Check();
  control.Report("read", 0.0);
  std::vector<FapPlayback> rows;
  for (const auto& path : job.faps) {
    rows.emplace_back(ReadPlayableFap(path));
    // The last frame is shown until (frames) / fps: a time up to there is inside the file.
    const double length = rows.back().duration_s();
    for (double t : job.times_s)
      if (t > length + 1e-9)
        throw Error("still at " + Seconds(t) + " lies past the end of " + path.string() + ", which lasts " + Seconds(length));
  }
  control.Report("rig the face", 0.0);
  FaceRenderer renderer(model, job.render);
  const int w = job.render.width, h = job.render.height;
  const int columns = static_cast<int>(job.times_s.size()), row_count = static_cast<int>(rows.size());
  RgbImage sheet(columns * w, row_count * h);
  RgbImage cell;
  for (int r = 0; r < row_count; ++r)
    for (int c = 0; c < columns; ++c) {
      control.ThrowIfCancelled();
      control.Report("render", static_cast<double>(r * columns + c) / (row_count * columns));
      const std::string label = job.labels.empty() ? job.faps[static_cast<std::size_t>(r)].stem().string()
                                                   : job.labels[static_cast<std::size_t>(r)];
      const double t = job.times_s[static_cast<std::size_t>(c)];
      renderer.SetCaptions(label, Seconds(t));
      const FapPlayback& row = rows[static_cast<std::size_t>(r)];
      renderer.Render(row.Frame(row.FrameAt(t)), cell);
      Paste(cell, sheet, c * w, r * h);
    }
  // Thin lines between the cells, drawn over their edges so the sheet keeps its size.
  for (int c = 1; c < columns; ++c) Fill(sheet, {c * w - 1, 0, c * w + 1, sheet.height}, 40, 40, 44);
  for (int r = 1; r < row_count; ++r) Fill(sheet, {0, r * h - 1, sheet.width, r * h + 1}, 40, 40, 44);
  return sheet;
}

ContactSheetSummary RenderContactSheet(const face::FaceModel& model, const ContactSheetJob& job, const JobControl& control) {
  CheckOption(!job.out.empty(), "ContactSheetJob", "out", job.out.string(), "must name a .png file");
  const RgbImage sheet = MakeContactSheet(model, job, control);
  control.Report("write", 1.0);
  WritePng(sheet, job.out);
  return {static_cast<int>(job.faps.size()), static_cast<int>(job.times_s.size()), sheet.width, sheet.height};
}

}  // namespace facecap::render
