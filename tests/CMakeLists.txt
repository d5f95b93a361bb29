find_package(GTest REQUIRED)
include(GoogleTest)

add_library(trajcat_test_support STATIC support/test_support.cpp)
target_include_directories(trajcat_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trajcat_test_support PUBLIC trajcat_core GTest::gtest)
target_compile_definitions(trajcat_test_support PUBLIC
  TRAJCAT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TRAJCAT_BINARY_DIR="${PROJECT_BINARY_DIR}")

# trajcat_add_tests(<area> DEPS ...): tests/<area>/*_test.cpp → trajcat_<area>_tests (label
# "unit", run by scripts/test.sh and CI); tests/<area>/*_longtest.cpp → trajcat_<area>_longtests
# (label "long", run with `ctest -L long`).
function(trajcat_add_tests area)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  foreach(kind test longtest)
    file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_${kind}.cpp)
    if(NOT sources)
      continue()
    endif()
    set(target trajcat_${area}_${kind}s)
    add_executable(${target} ${sources})
    target_link_libraries(${target} PRIVATE trajcat_test_support ${ARG_DEPS} GTest::gtest_main)
    if(kind STREQUAL "test")
      set(label unit)
    else()
      set(label long)
    endif()
    gtest_discover_tests(${target} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endforeach()
endfunction()

trajcat_add_tests(core DEPS trajcat_core)
trajcat_add_tests(data DEPS trajcat_data)
trajcat_add_tests(tools DEPS trajcat_data)
