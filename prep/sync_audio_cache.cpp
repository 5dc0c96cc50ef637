#include "prep/sync_audio_cache.h"

#include <mutex>

#include "core/io/audio_file.h"

namespace facecap::prep {
namespace {

namespace fs = std::filesystem;

// The last source file RunSync read, shared by the takes of one session recording.
struct AudioCache {
  std::mutex mutex;
  fs::path path;
  fs::file_time_type mtime;
  std::shared_ptr<const core::AudioTrack> audio;
};

}  // namespace

std::shared_ptr<const core::AudioTrack> CachedSyncAudio(const fs::path& path) {
  static AudioCache cache;
  std::lock_guard<std::mutex> lock(cache.mutex);
  const auto mtime = fs::last_write_time(path);
  if (!cache.audio || cache.path != path || cache.mtime != mtime) {
    cache.audio.reset();  // free the old file before reading the new one
    cache.audio = std::make_shared<const core::AudioTrack>(io::ReadAudio(path));
    cache.path = path;
    cache.mtime = mtime;
  }
  return cache.audio;
}


}  // namespace facecap::prep
