#include "apps/facecap/demo_stream.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <thread>

#include "acquisition/catalog/catalog.h"
#include "acquisition/qtm/qtm_client.h"
#include "acquisition/qtm/tracker_server.h"
#include "acquisition/recorder/recorder.h"
#include "core/error.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/take_info.h"

namespace facecap::cli {
namespace {

using Clock = std::chrono::steady_clock;

// Bit-exact equality of positions, NaN matching NaN (a missing marker stays missing).
bool SamePositions(const core::Take& a, const core::Take& b) {
  if (a.frame_count() != b.frame_count() || a.marker_names != b.marker_names) return false;
  for (Eigen::Index i = 0; i < a.positions.size(); ++i) {
    const float x = a.positions.data()[i], y = b.positions.data()[i];
    if (!(x == y || (std::isnan(x) && std::isnan(y)))) return false;
  }
  return true;
}

}  // namespace

StreamResult StreamAndRecord(const std::filesystem::path& simulated_session, const std::filesystem::path& recorded_session,
                             const std::string& emotion, int max_takes) {
  std::vector<std::string> ids;
  for (const auto& entry : std::filesystem::directory_iterator(simulated_session / "takes"))
    if (entry.path().filename().string().find("-" + emotion + "-") != std::string::npos)
      ids.push_back(entry.path().filename().string());
  std::sort(ids.begin(), ids.end());
  if (max_takes > 0 && static_cast<int>(ids.size()) > max_takes) ids.resize(static_cast<std::size_t>(max_takes));
  std::vector<core::Take> served;
  std::vector<core::TakeInfo> served_info;
  for (const auto& id : ids) {
    served.push_back(io::ReadC3d(simulated_session / "takes" / id / "markers.c3d"));
    served_info.push_back(core::TakeInfo::Load(core::TakeInfoPath(simulated_session, id)));
    // The tracker's clock of the session, so the recording keeps its capture times.
    served.back().metadata["capture_start_s"] = io::FormatDouble(served_info.back().capture_start_s.value_or(0.0));
  }
  if (served.empty()) throw Error("no " + emotion + " takes in " + simulated_session.string());

  acq::qtm::EmulatedTrackerOptions tracker_options;
  tracker_options.port = 0;          // any free loopback port
  tracker_options.autostart = false;  // the recorder drives the captures, as with QTM in master mode
  acq::qtm::EmulatedTracker tracker(served, tracker_options);
  tracker.Start();
  acq::qtm::QtmClientOptions client_options;
  client_options.port = tracker.port();
  acq::qtm::QtmClient client(client_options);
  client.Start();
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  while (client.status().state != acq::SourceState::kStreaming && Clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (client.status().state != acq::SourceState::kStreaming)
    throw Error("the QTM RT client did not connect to the emulated tracker: " + client.status().message);
  std::printf("   emulated QTM tracker on 127.0.0.1:%u, QTM RT client connected (protocol 1.28)\n", tracker.port());

  StreamResult result;
  std::filesystem::remove_all(recorded_session);
  std::filesystem::create_directories(recorded_session);
  acq::TakeRecorder recorder;
  for (std::size_t k = 0; k < served.size(); ++k) {
    const auto& id = ids[k];
    core::TakeInfo info;
    info.take_id = id;
    info.sentence_id = served_info[k].sentence_id;
    info.text = served_info[k].text;
    info.emotion = emotion;
    info.take_number = 1;
    // The audio recorder ran beside the tracker all session long (the same file as simulated).
    info.audio_file = served_info[k].audio_file;
    recorder.Begin(recorded_session, info, client.description());
    if (!client.StartCapture()) throw Error("the emulated tracker refused Start");
    // Frames until the capture stops and the stream goes quiet.
    bool stopped = false;
    auto last_frame = Clock::now();
    while (!(stopped && Clock::now() - last_frame > std::chrono::milliseconds(150)) &&
           Clock::now() - last_frame < std::chrono::seconds(5)) {
      if (auto frame = client.NextFrame(std::chrono::milliseconds(20))) {
        recorder.Add(*frame);
        last_frame = Clock::now();
      }
      for (const auto& event : client.TakeEvents()) {
        recorder.AddEvent(event);
        if (event.kind == acq::SourceEvent::Kind::kCaptureStopped) stopped = true;
      }
    }
    result.p99_latency_ms = std::max(result.p99_latency_ms, recorder.stats().p99_ms);
    const acq::TakeSummary summary = recorder.Finish();
    const core::Take recorded = io::ReadC3d(summary.take_dir / "markers.c3d");
    const bool same = SamePositions(served[k], recorded);
    result.mismatched_takes += same ? 0 : 1;
    ++result.takes;
    result.frames += summary.rows;
    result.dropped += summary.dropped_frames;
    std::printf("   %-20s %4lld frames streamed and recorded, %lld dropped, markers %s the served ones\n", id.c_str(),
                static_cast<long long>(summary.rows), static_cast<long long>(summary.dropped_frames),
                same ? "bit-identical to" : "DIFFERENT from");
  }
  client.Stop();
  tracker.Stop();
  // The rest of the session folder a lab would have beside the captures: the session description,
  // the marker layout, the prompts, the audio recorder's file and the aligner's labels.
  for (const char* name : {"session.json", "layout.json", "prompts.tsv"})
    std::filesystem::copy_file(simulated_session / name, recorded_session / name,
                               std::filesystem::copy_options::overwrite_existing);
  for (const char* folder : {"audio", "labels"})
    std::filesystem::copy(simulated_session / folder, recorded_session / folder,
                          std::filesystem::copy_options::recursive | std::filesystem::copy_options::overwrite_existing);
  return result;
}

}  // namespace facecap::cli
