facecap_add_test(simulator_test SOURCES simulator_test.cpp sim_test_support.cpp DEPS facecap_sim facecap_core LABEL sim)
facecap_add_test(sim_audio_test SOURCES sim_audio_test.cpp sim_test_support.cpp DEPS facecap_sim facecap_core PkgConfig::LTC LABEL sim)
facecap_add_test(sim_parts_test SOURCES sim_parts_test.cpp DEPS facecap_sim facecap_core LABEL sim)
facecap_add_test(realistic_actor_test SOURCES realistic_actor_test.cpp sim_test_support.cpp DEPS facecap_sim facecap_core LABEL sim)
