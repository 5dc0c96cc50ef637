#pragma once
// What the video writer and the video probe share around FFmpeg's libraries.
#include <string>

namespace facecap::render {

// libav prints encoder statistics and notes on stderr by default; facecap keeps stderr for its
// own progress and errors, and every failure comes back as a status code anyway. Idempotent.
void QuietLibav();
// libav's text for an error code.
std::string AvError(int code);

}  // namespace facecap::render
