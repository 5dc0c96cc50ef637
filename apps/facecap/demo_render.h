#pragma once
// The demo's last step: the talking head. Renders the synthesised sentence of every emotion
// (synth/<emotion>.fap with its .wav) as a video, and one contact sheet of the emotions at the
// same moments (the paper's Figure 2). Skipped, saying why, in a build without the renderer
// (FACECAP_BUILD_RENDER=OFF) and where no X display can be opened.
#include <filesystem>
#include <string>
#include <vector>

namespace facecap::cli {

struct DemoRenderResult {
  bool skipped = false;
  std::string skip_reason;
  std::vector<std::filesystem::path> videos;
  std::filesystem::path contact_sheet;
};

// Throws what the renderer throws for other failures (a file that cannot be read or written).
DemoRenderResult RenderDemoFaces(const std::filesystem::path& synth_dir, const std::vector<std::string>& emotions, int step);

}  // namespace facecap::cli
