#include "acquisition/audio/audio_devices.h"

#include "acquisition/audio/pulse_client.h"

namespace facecap::acq {
namespace {

struct Collected {
  std::vector<AudioDeviceInfo> devices;
  bool finished = false;
};

AudioDeviceInfo Describe(const char* name, const char* description, const pa_sample_spec& spec) {
  AudioDeviceInfo info;
  info.name = name ? name : "";
  info.description = description ? description : "";
  info.rate_hz = static_cast<int>(spec.rate);
  info.channels = spec.channels;
  return info;
}

void OnSource(pa_context*, const pa_source_info* source, int eol, void* user) {
  auto* collected = static_cast<Collected*>(user);
  if (eol != 0) {
    collected->finished = true;
    return;
  }
  AudioDeviceInfo info = Describe(source->name, source->description, source->sample_spec);
  info.is_monitor = source->monitor_of_sink != PA_INVALID_INDEX;
  collected->devices.push_back(std::move(info));
}

void OnSink(pa_context*, const pa_sink_info* sink, int eol, void* user) {
  auto* collected = static_cast<Collected*>(user);
  if (eol != 0) {
    collected->finished = true;
    return;
  }
  collected->devices.push_back(Describe(sink->name, sink->description, sink->sample_spec));
}

std::vector<AudioDeviceInfo> List(bool sources, std::string* error, const AudioListOptions& options) {
  if (error) error->clear();
  std::string why;
  try {
    pulse::Loop loop;
    pulse::Context context(loop);
    const auto deadline = pulse::Clock::now() + options.timeout;
    if (!context.Connect(options.server, deadline, &why)) {
      if (error) *error = why;
      return {};
    }
    Collected collected;
    pa_operation* operation = sources ? pa_context_get_source_info_list(context.get(), &OnSource, &collected)
                                      : pa_context_get_sink_info_list(context.get(), &OnSink, &collected);
    if (!pulse::Await(loop, operation, deadline) || !collected.finished) {
      if (error)
        *error = pulse::DescribeServer(options.server) + " did not list its " +
                 (sources ? "sources" : "sinks") + " in time";
      return {};
    }
    return collected.devices;
  } catch (const std::exception& e) {
    if (error) *error = e.what();
    return {};
  }
}

}  // namespace

std::vector<AudioDeviceInfo> ListAudioSources(std::string* error, const AudioListOptions& options) {
  return List(true, error, options);
}

std::vector<AudioDeviceInfo> ListAudioSinks(std::string* error, const AudioListOptions& options) {
  return List(false, error, options);
}

}  // namespace facecap::acq
