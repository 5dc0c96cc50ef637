facecap_add_library(facecap_prep
  SOURCES
    # Identify
    hungarian.cpp identify.cpp
    # Head frame and FAPs
    marker_artefacts.cpp head_frame.cpp head_frame_fit.cpp head_frame_slide.cpp head_frame_slide_model.cpp head_frame_session_gains.cpp
    fap_stage.cpp
    # Gaps and filter
    gap_fill.cpp gap_fill_methods.cpp gap_fill_pca.cpp gap_fill_validate.cpp filter.cpp
    # Sync
    sync_detect.cpp sync_ltc_decode.cpp sync_stage.cpp sync_cut.cpp sync_channel.cpp audio_import.cpp capture_match.cpp
    # Labels and export
    labels_stage.cpp aligner_export.cpp hdf5_util.cpp corpus_export.cpp h5_file.cpp h5_messages.cpp corpus_reader.cpp
    # Pipeline
    pipeline.cpp pipeline_load.cpp pipeline_options.cpp
  DEPS facecap_core
  PRIVATE_DEPS PkgConfig::LTC PkgConfig::HDF5 Threads::Threads)
