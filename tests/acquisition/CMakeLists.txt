set(acq_deps facecap_acquisition facecap_sim facecap_core)
# QTM RT protocol, client and emulated tracker
facecap_add_test(qtm_protocol_test SOURCES qtm_protocol_test.cpp DEPS ${acq_deps} LABEL acquisition)
facecap_add_test(qtm_conformance_test SOURCES qtm_conformance_test.cpp DEPS ${acq_deps} PkgConfig::TINYXML2 LABEL acquisition)
facecap_add_test(qtm_emulator_test SOURCES qtm_emulator_test.cpp DEPS ${acq_deps} PkgConfig::TINYXML2 LABEL acquisition TIMEOUT 180)
facecap_add_test(qtm_client_test SOURCES qtm_client_test.cpp DEPS ${acq_deps} LABEL acquisition TIMEOUT 120)
facecap_add_test(qtm_client_faults_test SOURCES qtm_client_faults_test.cpp DEPS ${acq_deps} LABEL acquisition TIMEOUT 120)
# Recorder (journal) and session catalog
facecap_add_test(recorder_test SOURCES recorder_test.cpp DEPS ${acq_deps} LABEL acquisition)
facecap_add_test(recorder_audio_test SOURCES recorder_audio_test.cpp DEPS ${acq_deps} LABEL acquisition)
facecap_add_test(recorder_crash_test SOURCES recorder_crash_test.cpp DEPS ${acq_deps} LABEL acquisition TIMEOUT 120)
facecap_add_test(catalog_test SOURCES catalog_test.cpp DEPS ${acq_deps} PkgConfig::SQLITE3 Threads::Threads LABEL acquisition)
# USB adapter and simulated device
facecap_add_test(usb_test SOURCES usb_test.cpp DEPS ${acq_deps} LABEL acquisition)
# Replay source
facecap_add_test(replay_test SOURCES replay_test.cpp DEPS ${acq_deps} LABEL acquisition)
# The frame queue, events and status every source shares
facecap_add_test(source_channel_test SOURCES source_channel_test.cpp DEPS ${acq_deps} LABEL acquisition TIMEOUT 120)
# Live audio through a private PulseAudio daemon per test
facecap_add_test(pulse_audio_test SOURCES pulse_audio_test.cpp DEPS ${acq_deps} LABEL acquisition TIMEOUT 180)
# The recording workflow: a replayed marker file and audio through a private PulseAudio daemon
facecap_add_test(recording_session_test SOURCES recording_session_test.cpp DEPS ${acq_deps} LABEL acquisition TIMEOUT 180)
# Hostile input: the emulated tracker against hostile clients (tracker-sim as a child for its memory)
facecap_add_test(tracker_server_hostile_test SOURCES tracker_server_hostile_test.cpp DEPS ${acq_deps} LABEL acquisition TIMEOUT 300)
if(TARGET tracker_server_hostile_test)
  add_dependencies(tracker_server_hostile_test facecap)
  target_compile_definitions(tracker_server_hostile_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
endif()
# Hostile input: a damaged recording journal loses only the damaged bytes
facecap_add_test(journal_damage_test SOURCES journal_damage_test.cpp DEPS ${acq_deps} LABEL acquisition)
if(TARGET journal_damage_test)
  add_dependencies(journal_damage_test facecap)
  target_compile_definitions(journal_damage_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
endif()
# What hostile sources can do to a take: frame-number jumps, lying descriptions, the per-take limit
facecap_add_test(hostile_recording_test SOURCES hostile_recording_test.cpp DEPS ${acq_deps} LABEL acquisition TIMEOUT 120)
