# End-to-end tests run the real `facecap` binary as a child process.
add_library(facecap_e2e_support STATIC e2e_support.cpp)
target_include_directories(facecap_e2e_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(facecap_e2e_support PUBLIC facecap_core)
target_compile_definitions(facecap_e2e_support PRIVATE FACECAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" FACECAP_CLI="$<TARGET_FILE:facecap>")

# The demo it runs ends by rendering seven videos (about a minute on 2 cores, more when shared).
facecap_add_test(cli_test SOURCES cli_test.cpp DEPS facecap_core nlohmann_json::nlohmann_json LABEL e2e TIMEOUT 900)
add_dependencies(cli_test facecap)
target_compile_definitions(cli_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
facecap_add_test(acquisition_cli_test SOURCES acquisition_cli_test.cpp
                 DEPS facecap_e2e_support facecap_sim facecap_core nlohmann_json::nlohmann_json LABEL e2e TIMEOUT 300)
add_dependencies(acquisition_cli_test facecap)
target_compile_definitions(acquisition_cli_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
# A capture day: tracker-sim playing audio into a private PulseAudio null sink, record, prep.
facecap_add_test(capture_day_test SOURCES capture_day_test.cpp
                 DEPS facecap_e2e_support facecap_acquisition facecap_prep facecap_sim facecap_core LABEL e2e TIMEOUT 300)
add_dependencies(capture_day_test facecap)
target_compile_definitions(capture_day_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
# Data safety: the overwrite rule of every command, read-only sessions, unreadable take records.
facecap_add_test(data_safety_test SOURCES data_safety_test.cpp
                 DEPS facecap_e2e_support facecap_core nlohmann_json::nlohmann_json LABEL e2e TIMEOUT 300)
add_dependencies(data_safety_test facecap)
target_compile_definitions(data_safety_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
# `facecap record` / `recover` against a hostile tracker and the journals it leaves, under RLIMIT_AS.
facecap_add_test(hostile_tracker_test SOURCES hostile_tracker_test.cpp
                 DEPS facecap_e2e_support facecap_acquisition facecap_core nlohmann_json::nlohmann_json LABEL e2e TIMEOUT 300)
add_dependencies(hostile_tracker_test facecap)
target_compile_definitions(hostile_tracker_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
# Hostile files through the CLI under an address-space limit (issue 14).
facecap_add_test(hostile_files_test SOURCES hostile_files_test.cpp
                 DEPS facecap_e2e_support facecap_core LABEL e2e TIMEOUT 300)
add_dependencies(hostile_files_test facecap)
target_compile_definitions(hostile_files_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
# facecap train / eval on hostile corpus.h5 files (issue 14), under an address-space limit.
facecap_add_test(hostile_corpus_test SOURCES hostile_corpus_test.cpp ../prep/tiny_corpus.cpp
                 DEPS facecap_e2e_support facecap_prep facecap_core PkgConfig::HDF5 LABEL e2e TIMEOUT 300)
add_dependencies(hostile_corpus_test facecap)
target_compile_definitions(hostile_corpus_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
facecap_add_test(face_cli_test SOURCES face_cli_test.cpp DEPS facecap_e2e_support facecap_core LABEL e2e TIMEOUT 120)
add_dependencies(face_cli_test facecap)
target_compile_definitions(face_cli_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
# `facecap render` (needs an X display: run.sh test wraps ctest in xvfb-run).
if(TARGET facecap_render)
  facecap_add_test(render_cli_test SOURCES render_cli_test.cpp ../render/render_test_support.cpp
                   DEPS facecap_e2e_support facecap_render facecap_core LABEL e2e TIMEOUT 300)
  add_dependencies(render_cli_test facecap)
  target_compile_definitions(render_cli_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
endif()
# `facecap fill`: any marker file filled, flags beside it, per-gap reports, options refused by name.
facecap_add_test(fill_cli_test SOURCES fill_cli_test.cpp
                 DEPS facecap_e2e_support facecap_core nlohmann_json::nlohmann_json LABEL e2e TIMEOUT 300)
add_dependencies(fill_cli_test facecap)
target_compile_definitions(fill_cli_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
# Options described once (issue 19): the prep, gap-fill and train tables through flags, config
# files and JSON in process; `facecap prep --config` / `facecap train --config` through the binary.
find_package(CLI11 REQUIRED)
facecap_add_test(option_tables_test SOURCES option_tables_test.cpp ${PROJECT_SOURCE_DIR}/apps/facecap/option_flags.cpp
                 DEPS facecap_prep facecap_training facecap_core CLI11::CLI11 LABEL e2e)
facecap_add_test(options_cli_test SOURCES options_cli_test.cpp
                 DEPS facecap_e2e_support facecap_core nlohmann_json::nlohmann_json LABEL e2e TIMEOUT 300)
add_dependencies(options_cli_test facecap)
target_compile_definitions(options_cli_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
