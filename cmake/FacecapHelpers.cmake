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

# facecap_add_test(NAME SOURCES ... DEPS ... LABEL module [ENV K=V ...])
# Every test binary shares tests/test_main.cpp (seeded, prints the seed) and knows the source
# root through FACECAP_SOURCE_DIR so fixtures are found by absolute path.
function(facecap_add_test name)
  cmake_parse_arguments(ARG "" "LABEL;TIMEOUT" "SOURCES;DEPS;ENV" ${ARGN})
  if(NOT FACECAP_BUILD_TESTS)
    return()
  endif()
  find_package(GTest REQUIRED)
  add_executable(${name} ${ARG_SOURCES} ${PROJECT_SOURCE_DIR}/tests/test_main.cpp
                         ${PROJECT_SOURCE_DIR}/tests/test_support.cpp)
  target_compile_options(${name} PRIVATE ${FACECAP_WARNINGS})
  target_compile_definitions(${name} PRIVATE FACECAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             FACECAP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gmock)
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
    add_executable(${target} ${ARG_SOURCES} ${PROJECT_SOURCE_DIR}/tests/fuzz/replay_main.cpp)
    add_test(NAME ${target}_corpus COMMAND ${target} ${corpus})
    set_tests_properties(${target}_corpus PROPERTIES LABELS fuzz)
  else()
    return()
  endif()
  target_compile_options(${target} PRIVATE ${FACECAP_WARNINGS})
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS})
endfunction()
