#pragma once
// The sources and sinks a PulseAudio server offers (for `facecap devices`, the studio's source
// lists and error messages). Never throws for server problems.
#include <chrono>
#include <string>
#include <vector>

namespace facecap::acq {

struct AudioDeviceInfo {
  std::string name;         // what goes after pulse:// ("fcsink.monitor")
  std::string description;  // human-readable ("Monitor of Null Output")
  int rate_hz = 0;          // the device's own sample rate
  int channels = 0;
  bool is_monitor = false;  // a sink's monitor (records what that sink plays)
  std::string Url() const { return "pulse://" + name; }
};

struct AudioListOptions {
  std::string server;                             // "" = libpulse's default server
  std::chrono::milliseconds timeout{2000};        // connection + query, bounded
};

// The server's sources / sinks in its index order. When the server cannot be reached (or does not
// answer within the timeout) the list is empty and `error`, when given, says why, naming the server.
std::vector<AudioDeviceInfo> ListAudioSources(std::string* error = nullptr, const AudioListOptions& options = {});
std::vector<AudioDeviceInfo> ListAudioSinks(std::string* error = nullptr, const AudioListOptions& options = {});

}  // namespace facecap::acq
