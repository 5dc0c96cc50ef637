#pragma once
// The two things `facecap render` makes, as library calls the CLI and the studio (and the demo)
// share: a video of a .fap stream on the face with its audio, and a contact sheet of stills —
// rows of .fap files (e.g. one utterance in several emotions) by columns of times, like the
// paper's Figure 2. Each reads and checks every input before it writes anything.
#include <filesystem>
#include <string>
#include <vector>

#include "core/progress.h"
#include "face/face_model.h"
#include "render/face_renderer.h"
#include "render/video_writer.h"

namespace facecap::render {

struct FapVideoJob {
  std::filesystem::path fap;    // any MPEG-4 ASCII .fap; the video runs at its frame rate
  std::filesystem::path audio;  // optional WAV/FLAC, muxed as AAC
  int audio_channel = 0;        // the channel that holds the speech (a take's audio may carry a sync channel too)
  std::filesystem::path out;    // .mp4, .mov or .mkv
  RenderSettings render;        // size, view, look
  int crf = 20;

  // Throws OptionsError naming the field: fap and out set, out a video name, audio_channel >= 0,
  // the render settings' rules and an even size.
  void Check() const;
};

struct FapVideoSummary {
  VideoSummary video;
  double fap_duration_s = 0.0;
  double audio_source_s = 0.0;  // the audio file's length before it was fitted to the video
  // Set when the audio is more than a second longer or shorter than the FAPs (it is cut or
  // padded with silence to the video's length): callers show it as a warning.
  std::string note;
};

// Throws IoError / FormatError naming the input (an unreadable .fap or audio file, an audio
// channel it does not have), Error without a display, CancelledError when `control` asks.
FapVideoSummary RenderFapVideo(const face::FaceModel& model, const FapVideoJob& job, const JobControl& control = {});

struct ContactSheetJob {
  std::vector<std::filesystem::path> faps;  // one row each
  std::vector<std::string> labels;          // one per row; empty: the files' stems
  std::vector<double> times_s;              // one column each, in seconds, within every file
  std::filesystem::path out;                // .png
  RenderSettings render;                    // the size of one cell, view, look

  // Throws OptionsError naming the field: at least one file and one time, labels empty or one per
  // file, times finite and >= 0, out a .png, the render settings' rules.
  void Check() const;
};

struct ContactSheetSummary {
  int rows = 0, columns = 0;
  int width = 0, height = 0;  // columns × cell width, rows × cell height
};

// A time past a file's end is refused naming the file and its length.
ContactSheetSummary RenderContactSheet(const face::FaceModel& model, const ContactSheetJob& job,
                                       const JobControl& control = {});

// The contact sheet as a picture (RenderContactSheet without the file), for the studio and tests.
RgbImage MakeContactSheet(const face::FaceModel& model, const ContactSheetJob& job, const JobControl& control = {});

}  // namespace facecap::render
