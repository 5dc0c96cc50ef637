find_package(benchmark REQUIRED)

add_library(facecap_bench_support STATIC generated_take.cpp)
target_include_directories(facecap_bench_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(facecap_bench_support PUBLIC facecap_core)

# facecap_add_bench(NAME SOURCES ...): a google-benchmark program in build/bin.
function(facecap_add_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  facecap_add_executable(${name} SOURCES ${ARG_SOURCES}
                         DEPS facecap_bench_support ${ARG_DEPS} benchmark::benchmark)
endfunction()

# C3D read/write throughput on the one-hour take.
facecap_add_bench(bench_c3d SOURCES bench_c3d.cpp)
# QTM TSV and TRC read throughput on the one-hour take.
facecap_add_bench(bench_text_formats SOURCES bench_text_formats.cpp)
# A paper-scale simulated session (7 emotions × 75 sentences, session audio).
facecap_add_bench(bench_simulate SOURCES bench_simulate.cpp DEPS facecap_sim)
# Streaming through the emulated QTM tracker into the recorder (latency, drops, CPU).
facecap_add_bench(bench_acquisition SOURCES bench_acquisition.cpp DEPS facecap_acquisition)
# Prep on simulated sessions of 35, 140 and 560 takes (scaling and the paper-scale goal).
facecap_add_bench(bench_prep SOURCES bench_prep.cpp DEPS facecap_prep facecap_sim)
# Head frame, gap fill + filter and the sync scan one at a time at paper scale (once ctest timings).
facecap_add_bench(bench_prep_stages SOURCES bench_prep_stages.cpp DEPS facecap_prep facecap_sim)
# Training all emotions of a paper-scale corpus, scaling with corpus size, synthesis speed.
facecap_add_bench(bench_training SOURCES bench_training.cpp DEPS facecap_training facecap_prep facecap_sim)
# `facecap synth --labels` end to end on an hour of labels, per stage (read, synthesise, .fap, C3D).
facecap_add_bench(bench_synthesis SOURCES bench_synthesis.cpp DEPS facecap_training facecap_prep facecap_sim)
# FAP deformation of the talking-head face (frames/s with all 68 FAPs; goal >= 2 000 on one core).
facecap_add_bench(bench_face SOURCES bench_face.cpp DEPS facecap_face)
# The talking head's renderer: frames/s at 640×480, drawing alone and with H.264 encoding (needs xvfb-run).
if(TARGET facecap_render)
  facecap_add_bench(bench_render SOURCES bench_render.cpp DEPS facecap_render)
endif()
# The studio's benchmark lives in viewer/ (Qt stays there); built when the studio is.
if(TARGET facecap_viewer)
  facecap_add_bench(bench_viewer SOURCES ${PROJECT_SOURCE_DIR}/viewer/bench_viewer.cpp DEPS facecap_viewer facecap_sim facecap_prep)
  # UI-thread stalls of the studio window while recording, prepping and training (an event log,
  # not a google-benchmark loop: each phase runs once).
  facecap_add_executable(bench_studio_stalls SOURCES ${PROJECT_SOURCE_DIR}/viewer/bench_studio_stalls.cpp
                         DEPS facecap_viewer facecap_sim facecap_prep facecap_acquisition)
endif()
