# One way to declare every facecap target, so they all look the same.
include_guard(GLOBAL)

set(FACECAP_WARNINGS -Wall -Wextra -Wpedantic -Wnon-virtual-dtor)
# Shadowed locals: GCC spells it -Wshadow=local; clang's nearest is -Wshadow-uncaptured-local.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  list(APPEND FACECAP_WARNINGS -Wshadow=local)
elseif(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  list(APPEND FACECAP_WARNINGS -Wshadow-uncaptured-local)
endif()
# GCC 12 reports -Wrestrict inside libstdc++ for ordinary `std::string + "literal"` at -O2
# (GCC bug 105329, fixed in GCC 13); it is not about project code, so it is turned off there.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND FACECAP_WARNINGS -Wno-restrict)
endif()

# facecap_add_library(NAME SOURCES ... DEPS ... [PRIVATE_DEPS ...])
# Includes are rooted at the repository ("core/take.h").
function(facecap_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${FACECAP_WARNINGS})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

# facecap_add_executable(NAME SOURCES ... DEPS ...)
function(facecap_add_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${FACECAP_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
endfunction()

# ---- Tests -------------------------------------------------------------------------------------
# A cold build compiles each test file once: tests/test_main.cpp, tests/test_support.cpp and the
# support files that several tests list (tests/sim/sim_test_support.cpp, ...) go into OBJECT
# libraries built once and linked into every test that names them. OBJECT, not STATIC: every object
# is linked as before, so a support file's static registrations (viewer_test_support.cpp adds a
# gtest Environment) still run. With FACECAP_PCH (GCC) the third-party headers every test parses
# (gtest/gmock, Eigen's core, the standard library; plus Qt for the Qt-using tests) are
# precompiled once per family and reused by all its tests (docs/architecture.md "Build and tools").
option(FACECAP_PCH "Precompile the third-party headers shared by many files (GCC only)" ON)
set(FACECAP_USE_PCH OFF)
if(FACECAP_PCH AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(FACECAP_USE_PCH ON)
endif()

# gtest/gmock, Eigen's core and the standard headers most tests use. More is not better: GCC
# reads the whole header into every file, so a header few tests include (nlohmann/json,
# Eigen/Geometry) costs the others more than it saves (measured: docs/architecture.md "Build and tools").
set(FACECAP_TEST_PCH_HEADERS
    <gtest/gtest.h> <gmock/gmock.h> <Eigen/Core>
    <algorithm> <array> <chrono> <cmath> <cstdint> <cstdio> <cstring> <filesystem> <fstream>
    <functional> <map> <memory> <optional> <random> <set> <sstream> <string> <string_view> <vector>)
set(FACECAP_TEST_QT_PCH_HEADERS ${FACECAP_TEST_PCH_HEADERS} <QtCore> <QtGui> <QtWidgets> <QtTest>)
# Every test file compiles against these (facecap_core brings the same ones), so the definitions
# they impose (FMT_SHARED, SPDLOG_*) are the same in the header and in every file that reuses it.
set(FACECAP_TEST_BASE_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt spdlog::spdlog GTest::gtest GTest::gmock)
# The Qt targets of the studio: the Qt family's header is made with the same Qt definitions.
set(FACECAP_TEST_QT_TARGETS Qt6::Core Qt6::Gui Qt6::Widgets Qt6::OpenGL Qt6::OpenGLWidgets Qt6::Multimedia Qt6::Test)

# GCC refuses a precompiled header made with other code-generation flags (-fPIC against -fPIE) or
# other macro values: "plain" tests compile as executables do (-fPIE); "qt" tests, whose DEPS
# bring Qt (the viewer libraries or a Qt6:: target), take the -fPIC and definitions Qt imposes.
function(_facecap_test_family out)
  set(family plain)
  foreach(dep IN LISTS ARGN)
    if(dep MATCHES "^(Qt6::|facecap_viewer$|facecap_listener$)")
      set(family qt)
    endif()
  endforeach()
  set(${out} ${family} PARENT_SCOPE)
endfunction()

# What every test translation unit shares: warnings, includes, the source and binary roots, and
# for the plain family the executables' -fPIE, so objects and precompiled header agree.
function(_facecap_test_compile_setup target family)
  target_compile_options(${target} PRIVATE ${FACECAP_WARNINGS})
  target_compile_definitions(${target} PRIVATE FACECAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               FACECAP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  get_target_property(type ${target} TYPE)
  if(family STREQUAL "plain" AND NOT type STREQUAL "EXECUTABLE")
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE OFF)
    target_compile_options(${target} PRIVATE ${CMAKE_CXX_COMPILE_OPTIONS_PIE})
  endif()
  # CMake adds -Winvalid-pch: GCC says so when a file's flags do not fit the header.
  if(FACECAP_USE_PCH)
    # With the header precompiled, GCC 12 reports inside libstdc++ (char_traits.h, under
    # std::string's operator+) the -Wstringop-overflow and -Warray-bounds false positives it keeps
    # quiet without it: the family of GCC bug 105329 that FACECAP_WARNINGS already turns off as
    # -Wrestrict. Test files only, GCC 12 only.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
      target_compile_options(${target} PRIVATE -Wno-stringop-overflow -Wno-array-bounds)
    endif()
    if(NOT target STREQUAL "facecap_test_pch_${family}")
      _facecap_test_pch_owner(${family})
      target_precompile_headers(${target} REUSE_FROM facecap_test_pch_${family})
    endif()
  endif()
endfunction()

# The precompiled-header owner of a family: an object library of one empty file whose only product
# is the header every test of the family reuses.
function(_facecap_test_pch_owner family)
  set(owner facecap_test_pch_${family})
  if(TARGET ${owner})
    return()
  endif()
  set(stub ${PROJECT_BINARY_DIR}/tests/${owner}.cpp)
  file(CONFIGURE OUTPUT ${stub} CONTENT "// Compiled only to make the precompiled header of the ${family} tests.\n")
  add_library(${owner} OBJECT ${stub})
  target_link_libraries(${owner} PRIVATE ${FACECAP_TEST_BASE_DEPS})
  if(family STREQUAL "qt")
    target_link_libraries(${owner} PRIVATE ${FACECAP_TEST_QT_TARGETS})
    target_precompile_headers(${owner} PRIVATE ${FACECAP_TEST_QT_PCH_HEADERS})
  else()
    target_precompile_headers(${owner} PRIVATE ${FACECAP_TEST_PCH_HEADERS})
  endif()
  _facecap_test_compile_setup(${owner} ${family})
endfunction()

# facecap_test_main: tests/test_main.cpp (the seeded gtest main) and tests/test_support.cpp.
function(_facecap_test_main)
  if(TARGET facecap_test_main)
    return()
  endif()
  add_library(facecap_test_main OBJECT ${PROJECT_SOURCE_DIR}/tests/test_main.cpp
                                       ${PROJECT_SOURCE_DIR}/tests/test_support.cpp)
  target_link_libraries(facecap_test_main PRIVATE ${FACECAP_TEST_BASE_DEPS})
  _facecap_test_compile_setup(facecap_test_main plain)
endfunction()

# The OBJECT library of a support source that tests share. It is compiled with the DEPS (and so
# the family) of the first test that lists it: the context it was always compiled in. Later tests
# link its objects beside their own DEPS.
function(_facecap_test_support_objects out source)
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${source})
  string(MAKE_C_IDENTIFIER "${rel}" id)
  set(lib facecap_testobj_${id})
  if(NOT TARGET ${lib})
    _facecap_test_family(family ${ARGN})
    add_library(${lib} OBJECT ${source})
    target_link_libraries(${lib} PRIVATE ${ARGN} ${FACECAP_TEST_BASE_DEPS})
    _facecap_test_compile_setup(${lib} ${family})
  endif()
  set(${out} ${lib} PARENT_SCOPE)
endfunction()

# facecap_add_test(NAME SOURCES ... DEPS ... LABEL module [ENV K=V ...])
# Every test binary shares tests/test_main.cpp (seeded, prints the seed) and knows the source
# root through FACECAP_SOURCE_DIR so fixtures are found by absolute path. The first source is the
# test's own; the others are support files, compiled once however many tests list them.
function(facecap_add_test name)
  cmake_parse_arguments(ARG "" "LABEL;TIMEOUT" "SOURCES;DEPS;ENV" ${ARGN})
  if(NOT FACECAP_BUILD_TESTS)
    return()
  endif()
  find_package(GTest REQUIRED)
  _facecap_test_main()
  list(POP_FRONT ARG_SOURCES own_source)
  set(support_objects)
  foreach(source IN LISTS ARG_SOURCES)
    get_filename_component(source ${source} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
    _facecap_test_support_objects(objects ${source} ${ARG_DEPS})
    list(APPEND support_objects ${objects})
  endforeach()
  _facecap_test_family(family ${ARG_DEPS})
  add_executable(${name} ${own_source})
  _facecap_test_compile_setup(${name} ${family})
  target_link_libraries(${name} PRIVATE ${support_objects} facecap_test_main ${ARG_DEPS} ${FACECAP_TEST_BASE_DEPS})
  add_test(NAME ${name} COMMAND ${name})
  set(props LABELS "${ARG_LABEL}")
  if(ARG_TIMEOUT)
    list(APPEND props TIMEOUT ${ARG_TIMEOUT})
  endif()
  if(ARG_ENV)
    list(APPEND props ENVIRONMENT "${ARG_ENV}")
  endif()
  set_tests_properties(${name} PROPERTIES ${props})
endfunction()

# facecap_add_fuzzer(NAME SOURCES ... DEPS ...): a libFuzzer target `fuzz_NAME` with its seed corpus
# in tests/fuzz/corpus/NAME. With FACECAP_FUZZ=ON (clang) it is a real libFuzzer binary; in normal
# builds the same entry point is linked with a replay main and run over the seed corpus as a ctest,
# so every target keeps compiling and the corpus never regresses.
function(facecap_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  set(target fuzz_${name})
  set(corpus ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/${name})
  if(FACECAP_FUZZ)
    add_executable(${target} ${ARG_SOURCES})
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    if(NOT TARGET facecap_fuzz_all)
      add_custom_target(facecap_fuzz_all)
    endif()
    add_dependencies(facecap_fuzz_all ${target})
  elseif(FACECAP_BUILD_TESTS)
    # The replay main is compiled once for all targets (an OBJECT library: linked as before).
    if(NOT TARGET facecap_fuzz_replay_main)
      add_library(facecap_fuzz_replay_main OBJECT ${PROJECT_SOURCE_DIR}/tests/fuzz/replay_main.cpp)
      target_compile_options(facecap_fuzz_replay_main PRIVATE ${FACECAP_WARNINGS})
    endif()
    add_executable(${target} ${ARG_SOURCES})
    target_link_libraries(${target} PRIVATE facecap_fuzz_replay_main)
    add_test(NAME ${target}_corpus COMMAND ${target} ${corpus})
    set_tests_properties(${target}_corpus PROPERTIES LABELS fuzz)
  else()
    return()
  endif()
  target_compile_options(${target} PRIVATE ${FACECAP_WARNINGS})
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS})
endfunction()
