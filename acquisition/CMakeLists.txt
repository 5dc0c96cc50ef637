facecap_add_library(facecap_acquisition
  SOURCES
    frame.cpp marker_source.cpp
    # QTM RT protocol, client and emulated tracker
    qtm/protocol.cpp qtm/protocol_components.cpp qtm/parameters_xml.cpp qtm/tracker_server.cpp qtm/tracker_commands.cpp qtm/qtm_client.cpp qtm/qtm_client_udp.cpp qtm/discovery.cpp
    # Recorder (journal) and session catalog
    recorder/journal.cpp recorder/journal_records.cpp recorder/recorder.cpp recorder/take_finaliser.cpp recorder/take_audio.cpp recorder/recording_session.cpp catalog/catalog.cpp catalog/session_folder.cpp
    # USB adapter and simulated device
    usb/usb_framing.cpp usb/libusb_transport.cpp usb/simulated_usb_device.cpp usb/usb_source.cpp
    # Replay source
    replay/replay_source.cpp
    # Live audio through PulseAudio (record source, playback sink, device lists, private server)
    audio/audio_source.cpp audio/audio_devices.cpp audio/pulse_client.cpp audio/pulse_source.cpp audio/pulse_sink.cpp
    audio/pulse_server.cpp audio/session_audio_player.cpp
  DEPS facecap_core facecap_sim
  PRIVATE_DEPS PkgConfig::TINYXML2 PkgConfig::SQLITE3 PkgConfig::LIBUSB PkgConfig::LIBPULSE Threads::Threads)
# The emulated tracker's per-client send queues and the journal's resynchronising reader
target_sources(facecap_acquisition PRIVATE qtm/tracker_client.cpp qtm/tracker_settings.cpp qtm/tracker_takes.cpp recorder/journal_reader.cpp)
