# Render suites: offscreen VTK needs an X display, so they run under xvfb-run (run.sh test wraps
# ctest in it; by hand: xvfb-run -a -s "-screen 0 1280x800x24" ctest -L render).
set(render_deps facecap_render facecap_face facecap_core)
facecap_add_test(render_test SOURCES render_test.cpp render_test_support.cpp DEPS ${render_deps} LABEL render TIMEOUT 300)
facecap_add_test(video_test SOURCES video_test.cpp render_test_support.cpp DEPS ${render_deps} LABEL render TIMEOUT 300)
