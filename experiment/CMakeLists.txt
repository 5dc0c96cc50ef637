# The perceptual test (issue 15, docs/experiment.md): designs, listeners' orders and answers, the
# statistics and the listener session, Qt-free. A module of its own rather than a workflow: it
# has files and rules of its own (EXP/), and its make step needs the renderer, which workflows/
# must not (render is optional), so making stimuli is a second library built with render only.
facecap_add_library(facecap_experiment
  SOURCES experiment_design.cpp trial_order.cpp answers.cpp analysis.cpp
          listener_session.cpp stimulus_sentences.cpp
  DEPS facecap_training facecap_prep facecap_core nlohmann_json::nlohmann_json)
if(TARGET facecap_render)
  facecap_add_library(facecap_experiment_make
    SOURCES make_experiment.cpp
    DEPS facecap_experiment facecap_render facecap_face facecap_training)
endif()
