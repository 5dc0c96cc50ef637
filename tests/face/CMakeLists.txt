set(face_deps facecap_face)
facecap_add_test(face_prepare_test SOURCES face_prepare_test.cpp DEPS ${face_deps} LABEL face)
facecap_add_test(face_rig_test SOURCES face_rig_test.cpp DEPS ${face_deps} LABEL face)
facecap_add_test(face_deformer_test SOURCES face_deformer_test.cpp face_test_support.cpp DEPS ${face_deps} LABEL face)
# The simulated actor gives whole poses as facecap's data has them (ground truth comes from sim/).
facecap_add_test(face_validity_test SOURCES face_validity_test.cpp face_test_support.cpp DEPS ${face_deps} facecap_sim LABEL face)
# A recorded take's FAPs on the face: feature-point displacement against the markers' (prep on a
# simulated session).
facecap_add_test(face_marker_correlation_test SOURCES face_marker_correlation_test.cpp face_test_support.cpp
                 ../sim/sim_test_support.cpp DEPS ${face_deps} facecap_prep facecap_sim LABEL face TIMEOUT 600)
