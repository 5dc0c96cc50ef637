facecap_add_library(facecap_sim
  SOURCES
    actor.cpp articulators.cpp articulation.cpp head_motion.cpp tracker_model.cpp tracker_artefacts.cpp sync_signal.cpp
    actor_realistic.cpp realistic_face.cpp skin_slide.cpp
    session_audio.cpp aligner_errors.cpp session_writer.cpp simulator.cpp
    phone_timing.cpp time_stretch.cpp
  DEPS facecap_core
  PRIVATE_DEPS PkgConfig::LTC)
