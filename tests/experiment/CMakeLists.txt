# The perceptual test's library: orders, answers, statistics, design files, sessions, analysis.
facecap_add_test(experiment_test SOURCES experiment_test.cpp experiment_test_support.cpp
                 DEPS facecap_experiment LABEL experiment)
