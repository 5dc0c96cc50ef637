#include "render/libav_support.h"

extern "C" {
#include <libavutil/error.h>
#include <libavutil/log.h>
}

namespace facecap::render {

void QuietLibav() {
  static const bool quiet = [] {
    av_log_set_level(AV_LOG_ERROR);
    return true;
  }();
  (void)quiet;
}

std::string AvError(int code) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, text, sizeof text);
  return text;
}

}  // namespace facecap::render
