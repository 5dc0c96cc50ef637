set(prep_deps facecap_prep facecap_sim facecap_core)
# Identify
facecap_add_test(hungarian_test SOURCES hungarian_test.cpp DEPS ${prep_deps} LABEL prep)
facecap_add_test(identify_test SOURCES identify_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} LABEL prep)
# Head frame and FAPs
facecap_add_test(head_frame_test SOURCES head_frame_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} LABEL prep)
facecap_add_test(head_frame_slide_test SOURCES head_frame_slide_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} LABEL prep)
facecap_add_test(head_frame_session_gains_test SOURCES head_frame_session_gains_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} LABEL prep)
facecap_add_test(fap_stage_test SOURCES fap_stage_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} LABEL prep)
# Gaps and filter
facecap_add_test(gap_fill_test SOURCES gap_fill_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} LABEL prep)
facecap_add_test(filter_test SOURCES filter_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} LABEL prep)
# Sync
facecap_add_test(sync_test SOURCES sync_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} PkgConfig::LTC LABEL prep)
facecap_add_test(sync_ltc_test SOURCES sync_ltc_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} LABEL prep)
# Labels and export
facecap_add_test(labels_test SOURCES labels_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} LABEL prep)
facecap_add_test(corpus_export_test SOURCES corpus_export_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} PkgConfig::HDF5 LABEL prep)
facecap_add_test(corpus_reader_test SOURCES corpus_reader_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} PkgConfig::HDF5 LABEL prep)
# Pipeline
facecap_add_test(pipeline_test SOURCES pipeline_test.cpp DEPS ${prep_deps} PkgConfig::HDF5 LABEL prep)
# The Montreal Forced Aligner round trip (export, per-take TextGrids back into the corpus)
facecap_add_test(aligner_test SOURCES aligner_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} LABEL prep)
# Audio recorded elsewhere
facecap_add_test(audio_import_test SOURCES audio_import_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} LABEL prep)
# Hostile corpus.h5 files (issue 14): byte flips, fill-value bombs, lying shapes, other HDF5 layouts
facecap_add_test(corpus_hostile_test SOURCES corpus_hostile_test.cpp tiny_corpus.cpp DEPS ${prep_deps} PkgConfig::HDF5 LABEL prep)
# The gap filler against PCHIP and a plain PCA baseline (docs/gap-filling.md's table).
facecap_add_test(gap_fill_compare_test SOURCES gap_fill_compare_test.cpp gap_fill_measure.cpp ../sim/sim_test_support.cpp
                 DEPS ${prep_deps} LABEL prep)
facecap_add_test(gap_fill_real_test SOURCES gap_fill_real_test.cpp gap_fill_measure.cpp DEPS ${prep_deps} LABEL prep)
# Marker artefacts (label swaps, spikes, whole-face jumps) against the realistic session's truth
facecap_add_test(marker_artefacts_test SOURCES marker_artefacts_test.cpp ../sim/sim_test_support.cpp DEPS ${prep_deps} LABEL prep)
