facecap_add_library(facecap_training
  SOURCES
    pca.cpp coarticulation_cost.cpp coarticulation_values.cpp values_avx2.cpp coarticulation_fit.cpp coarticulation_compressed.cpp coarticulation_varpro.cpp
    model.cpp trainer.cpp synthesis.cpp synthesis_reach.cpp synthesis_tiles.cpp synthesis_output.cpp evaluation.cpp error_decomposition.cpp recognition.cpp
    plot.cpp plot_heatmap.cpp report.cpp emotion_classifier.cpp emotion_features.cpp recognition_table.cpp train_option_table.cpp
  DEPS facecap_core facecap_prep Ceres::ceres
  PRIVATE_DEPS Threads::Threads opencv_core opencv_imgproc opencv_imgcodecs)
