facecap_add_library(facecap_core
  SOURCES
    error.cpp log.cpp take.cpp marker_layout.cpp audio_track.cpp annotation.cpp fap_sequence.cpp
    io/file_util.cpp io/registry.cpp
    io/c3d.cpp
    io/qtm_tsv.cpp io/trc.cpp
    io/textgrid.cpp io/htk_label.cpp io/label_json.cpp io/bas_partitur.cpp
    io/audio_file.cpp io/fap_file.cpp
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt
  PRIVATE_DEPS PkgConfig::SNDFILE)
