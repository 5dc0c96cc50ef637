# facecap-studio (issue 7): the Qt6 desktop app over the same libraries the CLI uses.
# The root finds Qt6 (Core Gui Widgets OpenGL OpenGLWidgets Multimedia Test), MPI C and VTK. VTK is asked
# again here for exactly the modules the studio links: Debian's VTK 9.1 ships its Qt support for
# Qt5 only, so asking for every module would require Qt5 (ARCHITECTURE.md, known quirks).
find_package(VTK REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonColor CommonTransforms
  FiltersCore FiltersGeneral FiltersSources
  RenderingCore RenderingOpenGL2 RenderingFreeType RenderingLabel RenderingAnnotation
  InteractionStyle)
set(CMAKE_AUTOMOC ON)

facecap_add_library(facecap_viewer
  SOURCES
    studio_context.cpp session_document.cpp take_document.cpp take_edits.cpp frame_geometry.cpp
    label_document.cpp waveform.cpp acoustic_rows.cpp background_job.cpp error_report.cpp screenshot.cpp
    offscreen_gl.cpp vtk_gl_widget.cpp marker_scene.cpp marker_view.cpp
    takes_table_model.cpp session_browser.cpp new_session_dialog.cpp session_details_dialog.cpp session_form.cpp
    playback_clock.cpp audio_playback.cpp timeline_tracks.cpp timeline_tiers.cpp timeline_panel.cpp
    graph_series.cpp graph_pane.cpp graph_pane_plots.cpp
    sample_block.cpp label_edit.cpp label_plans.cpp label_history.cpp edit_journal.cpp unsaved_edits.cpp unsaved_prompt.cpp take_save.cpp take_revert.cpp
    scripted_edits.cpp
    cleaning_ops.cpp take_trim.cpp cleaning_panel.cpp cleaning_panel_edits.cpp gap_manager_model.cpp gap_manager.cpp recording_worker.cpp source_finder.cpp recording_panel.cpp prep_panel.cpp option_form.cpp
    rmse_chart.cpp synthesis_take.cpp training_panel.cpp residual_plot.cpp
    main_window.cpp studio_options.cpp face_view_tracks.cpp wheel_guard.cpp
  DEPS facecap_workflows facecap_training facecap_prep facecap_acquisition facecap_core nlohmann_json::nlohmann_json
       Qt6::Core Qt6::Gui Qt6::Widgets Qt6::OpenGL Qt6::OpenGLWidgets Qt6::Multimedia ${VTK_LIBRARIES})
target_compile_definitions(facecap_viewer PRIVATE FACECAP_VERSION="${PROJECT_VERSION}")
# The face view (the talking head beside the 3D view) and the video export (render::VideoWriter:
# H.264 with the take's sound) where the renderer is built.
if(TARGET facecap_render)
  target_sources(facecap_viewer PRIVATE face_view.cpp video_export.cpp)
  target_link_libraries(facecap_viewer PUBLIC facecap_render)
  # Only the window that hosts the view needs to know (a target-wide definition would change every
  # file's flags).
  set_source_files_properties(main_window.cpp PROPERTIES COMPILE_DEFINITIONS FACECAP_HAVE_FACE_VIEW=1)
endif()
# VTK's object factories (the OpenGL2 render window, FreeType text) register through autoinit.
vtk_module_autoinit(TARGETS facecap_viewer MODULES ${VTK_LIBRARIES})

facecap_add_executable(facecap-studio SOURCES main.cpp DEPS facecap_viewer)
target_compile_definitions(facecap-studio PRIVATE FACECAP_VERSION="${PROJECT_VERSION}")

# The perceptual test's listener session (issue 15, docs/experiment.md): a window and an executable
# of their own (facecap-listen EXP --listener ID), over the Qt-free experiment library; the
# stimulus videos are decoded through the renderer's libav reader.
if(TARGET facecap_render)
  facecap_add_library(facecap_listener
    SOURCES listener_window.cpp
    DEPS facecap_viewer facecap_experiment facecap_render Qt6::Widgets)
  facecap_add_executable(facecap-listen SOURCES listener_main.cpp DEPS facecap_listener)
endif()
