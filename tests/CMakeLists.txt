find_package(GTest REQUIRED)
include(GoogleTest)

add_library(trajcat_test_support STATIC support/test_support.cpp)
target_include_directories(trajcat_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trajcat_test_support PUBLIC trajcat_core GTest::gtest)
target_compile_definitions(trajcat_test_support PUBLIC
  TRAJCAT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TRAJCAT_BINARY_DIR="${PROJECT_BINARY_DIR}")

# trajcat_add_tests(<area> DEPS ...): every tests/<area>/<name>_test.cpp becomes its own
# executable trajcat_<area>_<name>_test (label "unit": run by scripts/test.sh and CI); every
# <name>_longtest.cpp becomes trajcat_<area>_<name>_longtest (label "long": `ctest -L long`).
# One executable per file keeps a broken or slow file from holding up the others.
function(trajcat_add_tests area)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cpp
                                      ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_longtest.cpp)
  foreach(source ${sources})
    get_filename_component(name ${source} NAME_WE)
    set(target trajcat_${area}_${name})
    add_executable(${target} ${source})
    target_link_libraries(${target} PRIVATE trajcat_test_support ${ARG_DEPS} GTest::gtest_main)
    if(name MATCHES "_longtest$")
      set(label long)
    else()
      set(label unit)
    endif()
    gtest_discover_tests(${target} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endforeach()
endfunction()

trajcat_add_tests(core DEPS trajcat_core)
trajcat_add_tests(data DEPS trajcat_data)
trajcat_add_tests(tools DEPS trajcat_data)
