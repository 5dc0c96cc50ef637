#pragma once
// Shared by the audio readers (audio_file.cpp, audio_stream.cpp): the rules of audio_file.h for
// what a file may claim, and libsndfile's handle. Internal to core/io.
#include <sndfile.h>

#include <cstdint>
#include <memory>
#include <string>

#include "core/error.h"

namespace facecap::io::detail {

struct SndfileCloser {
  void operator()(SNDFILE* file) const { sf_close(file); }
};
using SndfileHandle = std::unique_ptr<SNDFILE, SndfileCloser>;

// The error for audio beyond AudioSampleBudget(file_bytes); `what` says what the file claimed.
FormatError AudioOverBudget(const std::string& source, std::uint64_t file_bytes, const std::string& what);
// Channels, rate and declared length against the limits; throws FormatError naming `source`.
void CheckAudioHeader(const SF_INFO& info, const std::string& source, std::uint64_t file_bytes);
// libsndfile could not open or decode `source` (`file` may be null).
[[noreturn]] void ThrowUnreadable(const std::string& source, SNDFILE* file);

}  // namespace facecap::io::detail
