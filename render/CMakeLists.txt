# The talking head's renderer (issue 15): the face drawn with VTK offscreen, videos with their
# audio through FFmpeg's libraries, contact sheets. Qt-free; VTK and FFmpeg stay in this module.
# The root finds MPI C (Debian's VTK config needs it) and the libav pkg-config modules.
find_package(VTK REQUIRED COMPONENTS
  CommonCore CommonDataModel RenderingCore RenderingOpenGL2 RenderingFreeType IOImage)
find_package(X11 REQUIRED)
facecap_add_library(facecap_render
  SOURCES face_look.cpp vertex_normals.cpp face_scene.cpp face_renderer.cpp rgb_image.cpp fap_playback.cpp
          video_writer.cpp video_probe.cpp libav_support.cpp render_jobs.cpp
  DEPS facecap_face facecap_core ${VTK_LIBRARIES}
  PRIVATE_DEPS X11::X11 PkgConfig::LIBAV)
# VTK's object factories (the OpenGL2 render window, FreeType text) register through autoinit.
vtk_module_autoinit(TARGETS facecap_render MODULES ${VTK_LIBRARIES})
