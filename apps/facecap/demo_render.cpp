#include "apps/facecap/demo_render.h"

#include <algorithm>
#include <cstdio>

#include "apps/facecap/cli_common.h"
#include "core/error.h"
#ifdef FACECAP_HAVE_RENDER
#include "face/face_model.h"
#include "render/face_renderer.h"
#include "render/render_jobs.h"
#endif

namespace facecap::cli {

DemoRenderResult RenderDemoFaces(const std::filesystem::path& synth_dir, const std::vector<std::string>& emotions, int step) {
  DemoRenderResult result;
  std::printf("%d. the talking head: the synthesised sentence of every emotion as a video with its speech, and a contact "
              "sheet → %s/\n",
              step, synth_dir.c_str());
#ifndef FACECAP_HAVE_RENDER
  (void)emotions;
  result.skipped = true;
  result.skip_reason = "this facecap was built without the renderer (FACECAP_BUILD_RENDER=OFF)";
#else
  try {
    render::RequireDisplay();
  } catch (const Error& e) {
    result.skipped = true;
    result.skip_reason = e.what();
  }
  if (!result.skipped) {
    const face::FaceModel model = face::LoadFaceModel(face::ShippedFaceDir());
    // 480×360 keeps the seven videos to about a minute on a software renderer (bench_render:
    // ≈ 25 frames/s at 640×480 with the encoder); `facecap render` makes any size.
    render::RenderSettings settings;
    settings.width = 480;
    settings.height = 360;
    double shortest_s = 0.0;
    for (const auto& emotion : emotions) {
      render::FapVideoJob job;
      job.fap = synth_dir / (emotion + ".fap");
      job.audio = synth_dir / (emotion + ".wav");
      job.out = synth_dir / (emotion + ".mp4");
      job.render = settings;
      const render::FapVideoSummary video =
          render::RenderFapVideo(model, job, {ProgressPrinter("   render " + emotion), {}});
      EndProgressLine();
      std::printf("   %-9s %s: %lld frames, %.2f s of %s, %.2f s of %s%s%s\n", emotion.c_str(), job.out.filename().c_str(),
                  static_cast<long long>(video.video.frames), video.video.duration_s, video.video.video_codec.c_str(),
                  video.video.audio_duration_s, video.video.audio_codec.c_str(), video.note.empty() ? "" : " — ",
                  video.note.c_str());
      result.videos.push_back(job.out);
      shortest_s = result.videos.size() == 1 ? video.fap_duration_s : std::min(shortest_s, video.fap_duration_s);
    }
    // The same three moments of the sentence in every emotion, inside the shortest rendition.
    render::ContactSheetJob sheet;
    for (const auto& emotion : emotions) sheet.faps.push_back(synth_dir / (emotion + ".fap"));
    sheet.labels = emotions;
    for (double share : {0.3, 0.5, 0.7}) sheet.times_s.push_back(share * shortest_s);
    sheet.out = synth_dir / "contact_sheet.png";
    sheet.render.width = 240;
    sheet.render.height = 300;
    const render::ContactSheetSummary summary = render::RenderContactSheet(model, sheet);
    std::printf("   contact sheet %s: %d emotions × %d moments (%.2f, %.2f, %.2f s), %d×%d pixels\n",
                sheet.out.filename().c_str(), summary.rows, summary.columns, sheet.times_s[0], sheet.times_s[1],
                sheet.times_s[2], summary.width, summary.height);
    result.contact_sheet = sheet.out;
  }
#endif
  if (result.skipped) std::printf("   skipped: %s\n", result.skip_reason.c_str());
  std::printf("\n");
  return result;
}

}  // namespace facecap::cli
