#pragma once
// The demo's training half: prep the simulated session into a corpus, train one model per emotion,
// synthesise a sentence that is not in the corpus in every emotion, evaluate against the
// baselines with a report, and render the syntheses on the talking head (demo_render.h: videos
// and a contact sheet; skipped without the renderer or a display). Returns a process status
// (0 = every check passed).
#include <filesystem>

namespace facecap::cli {

int RunTrainingDemo(const std::filesystem::path& demo_dir, const std::filesystem::path& session, int step);

}  // namespace facecap::cli
