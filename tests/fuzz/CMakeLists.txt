# One libFuzzer target per parser; seed corpora live in tests/fuzz/corpus/<name>/.
facecap_add_fuzzer(c3d SOURCES fuzz_c3d.cpp DEPS facecap_core)
facecap_add_fuzzer(qtm_tsv SOURCES fuzz_qtm_tsv.cpp DEPS facecap_core)
facecap_add_fuzzer(trc SOURCES fuzz_trc.cpp DEPS facecap_core)
facecap_add_fuzzer(textgrid SOURCES fuzz_textgrid.cpp DEPS facecap_core)
facecap_add_fuzzer(label_formats SOURCES fuzz_label_formats.cpp DEPS facecap_core)
facecap_add_fuzzer(fap SOURCES fuzz_fap.cpp DEPS facecap_core)
facecap_add_fuzzer(usb_framing SOURCES fuzz_usb_framing.cpp DEPS facecap_acquisition)
facecap_add_fuzzer(qtm_packets SOURCES fuzz_qtm_packets.cpp DEPS facecap_acquisition)
