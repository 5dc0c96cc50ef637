# Viewer suites: gtest binaries that drive the real widgets with QTest (mouse, keys, signal spies)
# under xvfb-run (run.sh test wraps ctest in it). Screenshots go to <build>/viewer-screenshots.
set(viewer_test_deps facecap_viewer facecap_sim facecap_acquisition facecap_prep facecap_core Qt6::Test)
facecap_add_test(viewer_core_test SOURCES viewer_core_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 300)
facecap_add_test(viewer_acoustics_test SOURCES viewer_acoustics_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 300)
facecap_add_test(viewer_widgets_test SOURCES viewer_widgets_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 600)
facecap_add_test(viewer_workflows_test SOURCES viewer_workflows_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 600)
facecap_add_test(viewer_cleaning_test SOURCES viewer_cleaning_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 600)
facecap_add_test(viewer_prep_test SOURCES viewer_prep_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 600)
# The Prep panel's option form from prep's option table (issue 19).
facecap_add_test(viewer_options_test SOURCES viewer_options_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 600)
facecap_add_test(viewer_training_test SOURCES viewer_training_test.cpp viewer_test_support.cpp
                 DEPS facecap_training ${viewer_test_deps} LABEL viewer TIMEOUT 900)
facecap_add_test(viewer_export_test SOURCES viewer_export_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 600)
# Runs `facecap view` (which execs facecap-studio next to it) as a child process.
if(TARGET viewer_export_test)
  add_dependencies(viewer_export_test facecap facecap-studio)
endif()
facecap_add_test(viewer_recording_test SOURCES viewer_recording_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 300)
# Runs `facecap record` into a session the studio created.
if(TARGET viewer_recording_test)
  add_dependencies(viewer_recording_test facecap)
endif()
# A capture day in the studio: an emulated tracker with its audio through a private PulseAudio
# daemon, recorded, trimmed, prepped and trained on through the panels.
facecap_add_test(viewer_capture_day_test SOURCES viewer_capture_day_test.cpp viewer_test_support.cpp
                 DEPS facecap_training ${viewer_test_deps} LABEL viewer TIMEOUT 600)
# The unsaved-changes prompts, saved label edits and revert; the crash journal, which runs
# facecap-studio as a child process and kills it.
facecap_add_test(viewer_unsaved_test SOURCES viewer_unsaved_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 600)
facecap_add_test(viewer_journal_test SOURCES viewer_journal_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 600)
if(TARGET viewer_journal_test)
  add_dependencies(viewer_journal_test facecap-studio)
endif()
# Issue 19's small things: Home/End, the window within the screen, prompt entries, status texts
# that follow the action, the wheel, Disconnect, `--help` without a display (runs facecap-studio
# as a child process), a failed --screenshot, filled colour, the marker kept by name.
facecap_add_test(viewer_polish_test SOURCES viewer_polish_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 600)
if(TARGET viewer_polish_test)
  add_dependencies(viewer_polish_test facecap-studio)
endif()
# The gap manager (issues 19 and 21): the gap table, fills with per-gap methods and chosen donors
# against prep's own RunGapFill, one undo per fill.
facecap_add_test(gap_manager_test SOURCES gap_manager_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 600)
# The graph pane (issue 19): readouts against the take's samples, the hour-long envelope against
# brute force, drag/click/wheel on the shared time, fixed and auto scales, the legend.
facecap_add_test(viewer_graph_test SOURCES viewer_graph_test.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 300)
# The perceptual test's listener window: a scripted listener clicks through a seeded stimulus list.
if(TARGET facecap_listener)
  facecap_add_test(listener_window_test
                   SOURCES listener_window_test.cpp viewer_test_support.cpp ../experiment/experiment_test_support.cpp
                   DEPS facecap_listener ${viewer_test_deps} LABEL viewer TIMEOUT 300)
endif()
# The face view (issue 15): recorded, synthesised and .fap streams on the talking head, where the
# renderer is built.
if(TARGET facecap_render)
  facecap_add_test(viewer_face_test SOURCES viewer_face_test.cpp viewer_test_support.cpp
                   DEPS facecap_training facecap_render ${viewer_test_deps} LABEL viewer TIMEOUT 900)
  # The video export of the 3D view (H.264 + the take's sound through render::VideoWriter).
  facecap_add_test(viewer_video_test SOURCES viewer_video_test.cpp viewer_test_support.cpp
                   DEPS facecap_render ${viewer_test_deps} LABEL viewer TIMEOUT 600)
endif()
# Praat-grade label editing (issue 19, "Labels"): every edit kind as data (applied and undone,
# JSON and journal round trips, stale edits refused, a UTF-16 short TextGrid kept so); in the
# studio saved, reopened, journalled and undone, the timeline's Praat gestures, Praat reading the
# result, play selection.
facecap_add_test(viewer_label_edits_test SOURCES viewer_label_edits_test.cpp label_test_support.cpp ../praat_support.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 300)
facecap_add_test(viewer_labels_test SOURCES viewer_labels_test.cpp label_test_support.cpp ../praat_support.cpp viewer_test_support.cpp
                 DEPS ${viewer_test_deps} LABEL viewer TIMEOUT 600)
