facecap_add_library(facecap_core
  SOURCES
    error.cpp log.cpp take.cpp marker_layout.cpp audio_track.cpp annotation.cpp fap_sequence.cpp
    session.cpp take_info.cpp utc_time.cpp emotion.cpp data_dir.cpp parallel.cpp memory.cpp option_table.cpp
    # MPEG-4 facial animation and articulation models
    mpeg4/fap_table.cpp mpeg4/fapu.cpp mpeg4/fap_map.cpp articulation/cohen_massaro.cpp articulation/second_order.cpp
    # Speech: espeak-ng front end, phone sets and viseme maps
    speech/espeak_frontend.cpp speech/viseme_map.cpp speech/prompts.cpp speech/acoustics.cpp
    io/file_util.cpp io/output_paths.cpp io/json_text.cpp io/json_fields.cpp io/byte_codec.cpp io/registry.cpp
    # C3D
    io/c3d.cpp io/c3d_read.cpp io/c3d_decode.cpp io/c3d_frame_count.cpp io/c3d_write.cpp io/mapped_file.cpp
    # QTM TSV and TRC
    io/qtm_tsv.cpp io/trc.cpp io/motive_csv.cpp io/text_table.cpp io/text_table_qtm_analog.cpp
    # Label files
    io/textgrid.cpp io/textgrid_tokenizer.cpp io/textgrid_writer.cpp io/textgrid_tiers.cpp io/text_encoding.cpp io/htk_label.cpp io/label_json.cpp io/bas_partitur.cpp
    # Audio and MPEG-4 FAP files
    io/audio_file.cpp io/audio_stream.cpp io/fap_file.cpp
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt
  PRIVATE_DEPS PkgConfig::SNDFILE PkgConfig::ESPEAK)
# Shipped data (data/) is found through the source tree in development builds.
target_compile_definitions(facecap_core PRIVATE FACECAP_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
