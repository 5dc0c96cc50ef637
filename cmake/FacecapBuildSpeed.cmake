# What makes a cold build cheaper without changing what is built (issue 16, docs/architecture.md
# "Build"): ccache that can cache files compiled against a precompiled header, and a faster linker.
include_guard(GLOBAL)

# ccache caches a file compiled with a GCC precompiled header only with these sloppiness settings
# (ccache manual, "Precompiled headers"); CMake passes the header as -include <absolute path>,
# which is the other condition. The launcher sets them itself so every build of this tree gets
# them, whatever the caller's environment (run.sh, a helper's command line, an IDE).
if(FACECAP_USE_PCH)
  set(launcher "${CMAKE_CXX_COMPILER_LAUNCHER}")
  if(launcher MATCHES "(^|/)ccache(;|$)" AND NOT launcher MATCHES "CCACHE_SLOPPINESS")
    find_program(FACECAP_ENV_PROGRAM env REQUIRED)
    string(REPLACE "," ";" sloppiness "$ENV{CCACHE_SLOPPINESS}")
    list(APPEND sloppiness pch_defines time_macros)
    list(REMOVE_DUPLICATES sloppiness)
    list(JOIN sloppiness "," sloppiness)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${FACECAP_ENV_PROGRAM} CCACHE_SLOPPINESS=${sloppiness} ${launcher})
  endif()
endif()
