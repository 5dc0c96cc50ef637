#include "prep/sync_channel.h"

#include <algorithm>

#include "core/error.h"

namespace facecap::prep {

ChannelView ViewSyncChannel(const io::AudioReader& recording, int channel, std::vector<float>& decoded) {
  const int channels = recording.channel_count();
  FACECAP_CHECK(channel >= 0 && channel < channels);
  if (const auto encoding = recording.stored_encoding()) {
    const std::span<const std::uint8_t> stored = recording.MapStored();
    return {stored.data() + static_cast<std::ptrdiff_t>(channel) * io::StoredSampleBytes(*encoding),
            recording.frame_count(), channels, *encoding};
  }
  // Decoded: all channels a block at a time, the sync channel kept.
  decoded.clear();
  decoded.reserve(static_cast<std::size_t>(recording.frame_count()));
  constexpr std::int64_t kBlockFrames = 1 << 16;
  std::vector<float> block(static_cast<std::size_t>(kBlockFrames * channels));
  for (std::int64_t first = 0;;) {
    const std::int64_t got = recording.ReadFloat(first, kBlockFrames, block.data());
    if (got <= 0) break;
    for (std::int64_t f = 0; f < got; ++f) decoded.push_back(block[static_cast<std::size_t>(f * channels + channel)]);
    first += got;
  }
  return {decoded.data(), static_cast<std::int64_t>(decoded.size()), 1};
}

}  // namespace facecap::prep
