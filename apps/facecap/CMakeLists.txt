find_package(CLI11 REQUIRED)
facecap_add_executable(facecap
  SOURCES main.cpp cli_common.cpp cmd_info.cpp cmd_dump.cpp cmd_convert.cpp cmd_formats.cpp cmd_demo.cpp
          demo_data.cpp cmd_simulate.cpp cmd_tracker_sim.cpp cmd_record.cpp
          demo_stream.cpp demo_training.cpp demo_render.cpp cmd_prep.cpp cmd_audio.cpp cmd_train.cpp cmd_synth.cpp cmd_eval.cpp cmd_view.cpp cmd_face.cpp
          cmd_experiment.cpp cmd_fill.cpp gap_fill_flags.cpp option_flags.cpp cmd_options.cpp
  DEPS facecap_core facecap_sim facecap_acquisition facecap_prep facecap_training facecap_workflows facecap_face facecap_experiment CLI11::CLI11
       nlohmann_json::nlohmann_json)
target_compile_definitions(facecap PRIVATE FACECAP_VERSION="${PROJECT_VERSION}")
# `facecap render` where the renderer is built (FACECAP_BUILD_RENDER: VTK offscreen and FFmpeg).
if(TARGET facecap_render)
  target_sources(facecap PRIVATE cmd_render.cpp)
  target_link_libraries(facecap PRIVATE facecap_render facecap_experiment_make)
  target_compile_definitions(facecap PRIVATE FACECAP_HAVE_RENDER=1)
endif()
