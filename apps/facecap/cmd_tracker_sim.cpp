// facecap tracker-sim: an emulated Qualisys QTM tracker (QTM RT protocol on real sockets) serving
// a recorded take, a simulated session's takes or any marker files, at their real frame rate.
// `facecap devices`: USB devices (libusb), QTM trackers that answer discovery, PulseAudio sources.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "acquisition/audio/audio_devices.h"
#include "acquisition/audio/session_audio_player.h"
#include "acquisition/qtm/discovery.h"
#include "acquisition/qtm/protocol.h"
#include "acquisition/qtm/tracker_server.h"
#include "acquisition/usb/libusb_transport.h"
#include "apps/facecap/cli_common.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "core/emotion.h"
#include "core/io/registry.h"
#include "sim/simulator.h"

namespace facecap::cli {
namespace {

volatile std::sig_atomic_t g_stop = 0;

// A session folder under the temp dir that lives as long as the tracker serves it.
struct TempSession {
  std::filesystem::path path = std::filesystem::temp_directory_path() /
                               ("facecap-tracker-sim-" + std::to_string(::getpid()));
  TempSession() { std::filesystem::remove_all(path); }
  ~TempSession() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
};
void OnSignal(int) { g_stop = 1; }

void AddTrackerSim(CLI::App& app) {
  auto* command = app.add_subcommand("tracker-sim", "Emulate a Qualisys QTM tracker (QTM RT protocol) serving recorded takes");
  struct Args {
    std::string session, emotion, bind = "127.0.0.1", faults, audio_out, audio_server, password;
    int simulate = 0, max_clients = acq::qtm::kMaxClients;
    std::uint64_t seed = 1;
    std::vector<std::string> files;
    int port = acq::qtm::kLittleEndianPort;
    bool discovery = false, loop = false, wait_for_start = false, unlabelled = false, udp_redirect = false;
    double pause = 0.5, handshake_timeout = 5.0;
  };
  auto args = std::make_shared<Args>();
  command->add_option("--session", args->session, "Serve the takes of this session folder, in take-id order");
  command->add_option("--emotion", args->emotion, "Only the session's takes of this emotion");
  command->add_option("--file", args->files, "Serve these marker files (any supported format) instead");
  command->add_option("--simulate", args->simulate,
                      "Serve the synthetic actor live: simulate N sentences (of --emotion, or all emotions) first");
  command->add_option("--seed", args->seed, "Seed of the simulated actor")->capture_default_str();
  command->add_option("--bind", args->bind, "Address to listen on (non-loopback only when you ask)")->capture_default_str();
  command->add_option("--port", args->port, "TCP command/data port (QTM: 22223; 0 = any free port)")->capture_default_str();
  command->add_flag("--discovery", args->discovery, "Answer QTM discovery on UDP 22226");
  command->add_flag("--loop", args->loop, "Start over after the last take");
  command->add_flag("--wait-for-start", args->wait_for_start, "Capture only when a master client sends Start");
  command->add_flag("--unlabelled", args->unlabelled,
                    "Serve unlabelled tracks: a session's markers_unlabelled.c3d, or --file tracks without identity "
                    "(no labels; every track in 3DNoLabels)");
  command->add_option("--max-clients", args->max_clients,
                      "Connections served at once; the next gets QTM's 'Connection refused. Max number of clients reached.'")
      ->capture_default_str();
  command->add_option("--password", args->password,
                      "TakeControl needs this password (QTM's 'Wrong or missing password' otherwise); default: none needed");
  command->add_option("--pause", args->pause, "Seconds between captures")->capture_default_str();
  command->add_option("--handshake-timeout", args->handshake_timeout,
                      "Close a connection that sends no command this many seconds after connecting")
      ->capture_default_str();
  command->add_flag("--allow-udp-redirect", args->udp_redirect,
                    "Let StreamFrames UDP:addr:port name another host than the client's own (QTM does; off for safety)");
  command->add_option("--fault", args->faults, "Faults: drop:P,disconnect-after:S,jitter-ms:J,corrupt:P[,seed:N]");
  command->add_option("--audio-out", args->audio_out,
                      "Play each take's audio (speech + sync) into this sink as its capture runs (pulse://SINK)");
  command->add_option("--audio-server", args->audio_server, "PulseAudio server of --audio-out (default: the user's)");
  command->callback([args] {
    const int sources = !args->session.empty() + !args->files.empty() + (args->simulate > 0);
    if (sources != 1) throw OptionsError("tracker-sim: give exactly one of --session, --file or --simulate N");
    std::vector<core::Take> takes;
    std::optional<TempSession> simulated;
    if (args->simulate > 0) {
      // The synthetic actor performs first (in a temporary session), then the tracker serves it.
      simulated.emplace();
      sim::SimulationOptions options;
      options.out_dir = simulated->path;
      options.sentences = args->simulate;
      options.seed = args->seed;
      options.unlabelled = args->unlabelled;  // markers_unlabelled.c3d too, to serve with --unlabelled
      if (!args->emotion.empty()) {
        const auto emotion = core::ParseEmotion(args->emotion);
        if (!emotion) throw OptionsError("--emotion \"" + args->emotion + "\" is not a known emotion");
        options.emotions = {*emotion};
      }
      sim::Simulate(options);
      takes = acq::qtm::EmulatedTracker::LoadSessionTakes(simulated->path, args->unlabelled, args->emotion);
    } else if (!args->session.empty()) {
      takes = acq::qtm::EmulatedTracker::LoadSessionTakes(args->session, args->unlabelled, args->emotion);
    } else {
      for (const auto& file : args->files) {
        takes.push_back(io::ReadTake(file));
        if (args->unlabelled) takes.back().metadata["labelling"] = "unlabelled";  // a C3D file cannot say so
      }
    }
    const std::size_t take_count = takes.size();
    // The sound card beside the tracker: each capture's audio plays as the capture runs.
    std::unique_ptr<acq::SessionAudioPlayer> player;
    if (!args->audio_out.empty()) {
      if (!args->files.empty()) throw OptionsError("--audio-out needs a session (--session or --simulate): files have no audio");
      std::vector<std::string> ids;
      for (const auto& take : takes) ids.push_back(take.metadata.at("take_id"));
      const std::filesystem::path session = simulated ? simulated->path : std::filesystem::path(args->session);
      const acq::AudioSinkOptions sink_options = acq::SessionAudioPlayer::SoundCardSinkOptions(args->audio_server);
      player = std::make_unique<acq::SessionAudioPlayer>(
          acq::ServedSessionAudio(session, ids),
          [&](const acq::AudioFormat& format) { return acq::OpenAudioSink(args->audio_out, format, sink_options); });
      player->Start();
    }
    acq::qtm::EmulatedTrackerOptions options;
    options.bind_address = args->bind;
    if (args->port < 0 || args->port > 65535) throw OptionsError("--port " + std::to_string(args->port) + " must be 0..65535");
    options.port = static_cast<std::uint16_t>(args->port);
    options.discovery = args->discovery;
    options.loop = args->loop;
    options.autostart = !args->wait_for_start;
    options.pause_between_takes_s = args->pause;
    if (!(args->handshake_timeout > 0 && args->handshake_timeout <= 3600))
      throw OptionsError("--handshake-timeout " + io::FormatDouble(args->handshake_timeout) + " must be in (0, 3600] seconds");
    options.handshake_timeout_ms = std::max(1, static_cast<int>(std::lround(args->handshake_timeout * 1000.0)));
    options.udp_redirect = args->udp_redirect;
    if (args->max_clients < 1 || args->max_clients > 64)
      throw OptionsError("--max-clients " + std::to_string(args->max_clients) + " must be in 1..64");
    options.max_clients = args->max_clients;
    options.password = args->password;
    options.faults = acq::qtm::TrackerFaults::Parse(args->faults);
    if (player) {
      options.capture_start_delay_s = acq::SessionAudioPlayer::kCaptureStartDelayS;
      options.on_capture_started = [&player](std::size_t take, auto frame0) { player->CaptureStarted(take, frame0); };
    }
    acq::qtm::EmulatedTracker tracker(std::move(takes), options);
    tracker.Start();
    std::printf("emulated QTM tracker on %s:%u serving %zu take(s) at %g Hz (%zu markers)%s\n", args->bind.c_str(),
                tracker.port(), take_count, tracker.description().rate_hz, tracker.description().marker_names.size(),
                player ? (", audio into " + args->audio_out).c_str() : "");
    std::fflush(stdout);
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    // Serve until every take has been captured (never, with --loop or --wait-for-start) or a signal.
    while (!g_stop) {
      if (!args->loop && !args->wait_for_start && tracker.WaitUntilFinished(std::chrono::milliseconds(100))) break;
      if (args->loop || args->wait_for_start) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    // Give clients a moment to drain the last frames before the sockets close.
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    tracker.Stop();
    if (player) {
      player->Stop();
      if (!player->error().empty()) std::fprintf(stderr, "facecap: warning: audio output stopped: %s\n", player->error().c_str());
    }
    std::printf("served %llu frames (%llu dropped by fault injection)\n",
                static_cast<unsigned long long>(tracker.frames_served()),
                static_cast<unsigned long long>(tracker.frames_dropped()));
  });
}

void AddDevices(CLI::App& app) {
  auto* command = app.add_subcommand(
      "devices", "List USB trackers/sync boxes (libusb), QTM trackers that answer discovery and PulseAudio sources");
  auto wait_ms = std::make_shared<int>(1000);
  auto pulse_server = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  command->add_option("--wait-ms", *wait_ms, "How long to wait for discovery replies")->capture_default_str();
  command->add_option("--pulse-server", *pulse_server,
                      "PulseAudio server to list (e.g. unix:/run/user/1000/pulse/native); default: libpulse's own lookup");
  command->add_flag("--json", *json,
                    "Print one JSON object {usb, trackers, audio_sources} (each with its error, if any) instead of text");
  command->callback([wait_ms, pulse_server, json] {
    std::string error;
    const auto usb = acq::ListUsbDevices(&error);
    acq::qtm::DiscoveryOptions discovery;
    discovery.wait = std::chrono::milliseconds(std::max(*wait_ms, 1));
    const auto trackers = acq::qtm::DiscoverTrackers(discovery);
    // pulse:// URLs for OpenAudioSource; without a reachable sound server, the reason instead.
    acq::AudioListOptions list;
    list.server = *pulse_server;
    std::string audio_error;
    const auto sources = acq::ListAudioSources(&audio_error, list);
    if (*json) {
      nlohmann::json out;
      out["usb"] = {{"error", error}, {"devices", nlohmann::json::array()}};
      for (const auto& device : usb) {
        char id[16];
        std::snprintf(id, sizeof(id), "%04x:%04x", device.vendor_id, device.product_id);
        out["usb"]["devices"].push_back({{"url", std::string("usb://") + id}, {"vendor_id", device.vendor_id},
                                         {"product_id", device.product_id}, {"bus", device.bus},
                                         {"address", device.address}, {"manufacturer", device.manufacturer},
                                         {"product", device.product}, {"known_name", device.known_name}});
      }
      out["trackers"] = {{"discovery_port", acq::qtm::kDiscoveryPort}, {"found", nlohmann::json::array()}};
      for (const auto& tracker : trackers)
        out["trackers"]["found"].push_back({{"url", tracker.Url()}, {"info", tracker.info}});
      out["audio_sources"] = {{"error", audio_error}, {"sources", nlohmann::json::array()}};
      for (const auto& source : sources)
        out["audio_sources"]["sources"].push_back({{"url", source.Url()}, {"rate_hz", source.rate_hz},
                                                   {"channels", source.channels}, {"monitor", source.is_monitor},
                                                   {"description", source.description}});
      std::printf("%s\n", out.dump(2).c_str());
      return;
    }
    std::printf("USB devices (%zu)%s\n", usb.size(), error.empty() ? "" : (" — " + error).c_str());
    for (const auto& device : usb)
      std::printf("  usb://%04x:%04x  bus %d address %d  %s %s%s\n", device.vendor_id, device.product_id, device.bus,
                  device.address, device.manufacturer.c_str(), device.product.c_str(),
                  device.known_name.empty() ? "" : ("  [" + device.known_name + "]").c_str());
    std::printf("QTM trackers answering discovery on UDP %u (%zu)\n", acq::qtm::kDiscoveryPort, trackers.size());
    for (const auto& tracker : trackers) std::printf("  %s  %s\n", tracker.Url().c_str(), tracker.info.c_str());
    std::printf("PulseAudio sources (%zu)%s\n", sources.size(), audio_error.empty() ? "" : (" — " + audio_error).c_str());
    for (const auto& source : sources)
      std::printf("  %s  %d Hz, %d channels%s  %s\n", source.Url().c_str(), source.rate_hz, source.channels,
                  source.is_monitor ? " (monitor)" : "", source.description.c_str());
  });
}

}  // namespace

void AddAcquisitionCommands(CLI::App& app) {
  AddTrackerSim(app);
  AddDevices(app);
}

}  // namespace facecap::cli
