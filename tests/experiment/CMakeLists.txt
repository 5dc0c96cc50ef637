# The perceptual test's library: orders, answers, statistics, design files, sessions, analysis.
facecap_add_test(experiment_test SOURCES experiment_test.cpp experiment_test_support.cpp
                 DEPS facecap_experiment LABEL experiment)
# `facecap experiment make` / `analyse` on a small simulated, prepped and trained session (needs an
# X display: run.sh test wraps ctest in xvfb-run).
if(TARGET facecap_render)
  facecap_add_test(experiment_make_test
                   SOURCES experiment_make_test.cpp ../render/render_test_support.cpp ../sim/sim_test_support.cpp
                   DEPS facecap_e2e_support facecap_experiment facecap_render facecap_training facecap_prep facecap_sim
                        facecap_core nlohmann_json::nlohmann_json
                   LABEL experiment TIMEOUT 600)
  add_dependencies(experiment_make_test facecap)
  target_compile_definitions(experiment_make_test PRIVATE FACECAP_CLI="$<TARGET_FILE:facecap>")
endif()
