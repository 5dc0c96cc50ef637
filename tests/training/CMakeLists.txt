
# Cost, fit, PCA and model files
facecap_add_test(coarticulation_fit_test SOURCES coarticulation_fit_test.cpp DEPS facecap_training LABEL training)
facecap_add_test(coarticulation_compressed_test SOURCES coarticulation_compressed_test.cpp DEPS facecap_training LABEL training)
facecap_add_test(values_kernel_test SOURCES values_kernel_test.cpp DEPS facecap_training LABEL training)
facecap_add_test(dominance_reach_test SOURCES dominance_reach_test.cpp DEPS facecap_training LABEL training)
facecap_add_test(synthesis_reach_test SOURCES synthesis_reach_test.cpp DEPS facecap_training LABEL training)
facecap_add_test(synthesis_tiles_test SOURCES synthesis_tiles_test.cpp DEPS facecap_training LABEL training)
facecap_add_test(model_test SOURCES model_test.cpp DEPS facecap_training LABEL training)
facecap_add_test(plot_test SOURCES plot_test.cpp DEPS facecap_training opencv_core opencv_imgcodecs LABEL training)
facecap_add_test(report_test SOURCES report_test.cpp DEPS facecap_training opencv_core opencv_imgcodecs PkgConfig::TINYXML2 LABEL training)
facecap_add_test(emotion_classifier_test SOURCES emotion_classifier_test.cpp DEPS facecap_training LABEL training)
# End to end on simulated sessions
facecap_add_test(training_test SOURCES training_test.cpp ../sim/sim_test_support.cpp
                 DEPS facecap_training facecap_prep facecap_sim LABEL training TIMEOUT 600)
facecap_add_test(recognition_test SOURCES recognition_test.cpp ../sim/sim_test_support.cpp
                 DEPS facecap_training facecap_prep facecap_sim LABEL training TIMEOUT 600)
facecap_add_test(error_decomposition_test SOURCES error_decomposition_test.cpp ../sim/sim_test_support.cpp
                 DEPS facecap_training facecap_prep facecap_sim LABEL training TIMEOUT 600)
