set(core_deps facecap_core)
facecap_add_test(core_model_test SOURCES core_model_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(take_info_test SOURCES take_info_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(file_util_test SOURCES file_util_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(registry_test SOURCES registry_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(parallel_test SOURCES parallel_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(audio_file_test SOURCES audio_file_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(audio_stream_test SOURCES audio_stream_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(fap_file_test SOURCES fap_file_test.cpp DEPS ${core_deps} LABEL core)
# C3D
facecap_add_test(c3d_test SOURCES c3d_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(c3d_real_test SOURCES c3d_real_test.cpp DEPS ${core_deps} LABEL core)
# QTM TSV and TRC
facecap_add_test(qtm_tsv_test SOURCES qtm_tsv_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(trc_test SOURCES trc_test.cpp DEPS ${core_deps} LABEL core)
# Label files
facecap_add_test(textgrid_test SOURCES textgrid_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(textgrid_praat_test SOURCES textgrid_praat_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(label_formats_test SOURCES label_formats_test.cpp DEPS ${core_deps} LABEL core)
# Across formats, through the registry
facecap_add_test(roundtrip_test SOURCES roundtrip_test.cpp DEPS ${core_deps} LABEL core)
# MPEG-4 facial animation and articulation models
facecap_add_test(mpeg4_test SOURCES mpeg4_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(articulation_test SOURCES articulation_test.cpp DEPS ${core_deps} LABEL core)
# Speech: espeak-ng front end, phone sets and viseme maps
facecap_add_test(espeak_frontend_test SOURCES espeak_frontend_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(viseme_map_test SOURCES viseme_map_test.cpp DEPS ${core_deps} LABEL core)
# Hostile and damaged input (issue 14)
facecap_add_test(c3d_hostile_test SOURCES c3d_hostile_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(c3d_repair_test SOURCES c3d_repair_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(c3d_chunked_write_test SOURCES c3d_chunked_write_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(file_safety_test SOURCES file_safety_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(text_writers_test SOURCES text_writers_test.cpp DEPS ${core_deps} LABEL core)
facecap_add_test(audio_hostile_test SOURCES audio_hostile_test.cpp DEPS ${core_deps} LABEL core)
