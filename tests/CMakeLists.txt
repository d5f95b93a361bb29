find_package(GTest REQUIRED)
include(GoogleTest)

add_library(trajcat_test_support STATIC support/test_support.cpp support/video_test_writer.cpp)
target_include_directories(trajcat_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# support/parquet_test_writer.cpp is the library trajcat_parquet_test_writer (fuzz/CMakeLists.txt).
target_link_libraries(trajcat_test_support PUBLIC trajcat_core GTest::gtest
                      trajcat_parquet_test_writer PkgConfig::FFMPEG)
# The tests' main (support/test_main.cpp): GoogleTest after the CLI's malloc tuning.
add_library(trajcat_test_main STATIC support/test_main.cpp)
target_link_libraries(trajcat_test_main PUBLIC trajcat_core GTest::gtest)
target_compile_definitions(trajcat_test_support PUBLIC
  TRAJCAT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TRAJCAT_BINARY_DIR="${PROJECT_BINARY_DIR}")

# trajcat_add_tests(<area> DEPS ...): every tests/<area>/<name>_test.cpp becomes its own
# executable trajcat_<area>_<name>_test (label "unit": run by scripts/test.sh and CI); every
# <name>_longtest.cpp becomes trajcat_<area>_<name>_longtest (label "long": `ctest -L long`).
# One executable per file keeps a broken or slow file from holding up the others. WHOLE: the
# executable is one ctest test (all its TESTs in one process) instead of one per TEST.
function(trajcat_add_tests area)
  cmake_parse_arguments(ARG "WHOLE" "" "DEPS;EXCLUDE" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cpp
                                      ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_longtest.cpp)
  foreach(excluded ${ARG_EXCLUDE})
    list(REMOVE_ITEM sources ${CMAKE_CURRENT_SOURCE_DIR}/${area}/${excluded})
  endforeach()
  foreach(source ${sources})
    get_filename_component(name ${source} NAME_WE)
    set(target trajcat_${area}_${name})
    add_executable(${target} ${source})
    target_link_libraries(${target} PRIVATE trajcat_test_support ${ARG_DEPS} trajcat_test_main)
    # The areas' private headers (src/<area>/*.h), for tests of internals: "data/hdf5_handles.h".
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src)
    if(name MATCHES "_longtest$")
      set(label long)
    else()
      set(label unit)
    endif()
    if(ARG_WHOLE)
      # One ctest entry per executable: every process of a libtorch-linked test spends about
      # 0.5 s loading libtorch and registering its operators, so one process per TEST (as
      # gtest_discover_tests runs them) cost more than the tests themselves.
      add_test(NAME ${target} COMMAND ${target})
      set_tests_properties(${target} PROPERTIES LABELS ${label})
    else()
      gtest_discover_tests(${target} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
    endif()
  endforeach()
endfunction()

trajcat_add_tests(core DEPS trajcat_core)
trajcat_add_tests(data DEPS trajcat_data)
trajcat_add_tests(sim DEPS trajcat_sim)
trajcat_add_tests(fuzz DEPS trajcat_fuzz_targets)
if(TARGET trajcat_codec)
  trajcat_add_tests(nn WHOLE DEPS trajcat_nn)
  # The few-row product's AVX2 kernel too, where the CPU would pick the AVX-512 one.
  add_test(NAME trajcat_nn_small_gemm_avx2_test COMMAND trajcat_nn_small_gemm_test)
  set_tests_properties(trajcat_nn_small_gemm_avx2_test PROPERTIES LABELS unit
                       ENVIRONMENT TRAJCAT_NO_AVX512=1)
  trajcat_add_tests(codec WHOLE DEPS trajcat_codec)
  trajcat_add_tests(policy WHOLE DEPS trajcat_eval)
  trajcat_add_tests(eval WHOLE DEPS trajcat_eval)
  # No shared precompiled header: gRPC's -pthread (_REENTRANT) would make it unusable.
  if(TARGET trajcat_serve)
    trajcat_add_tests(serve WHOLE DEPS trajcat_serve)
    # The Python client against the built `trajcat serve` (needs Debian's python3-grpcio).
    execute_process(COMMAND /usr/bin/python3 -c "import grpc, google.protobuf"
                    RESULT_VARIABLE python_grpc_missing OUTPUT_QUIET ERROR_QUIET)
    if(NOT python_grpc_missing AND TARGET trajcat_serve_python)
      add_test(NAME trajcat_serve_python_client
               COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/serve/python_client_test.py
                       --trajcat $<TARGET_FILE:trajcat-full> --pythonpath ${PROJECT_BINARY_DIR}/python)
      set_tests_properties(trajcat_serve_python_client PROPERTIES LABELS unit TIMEOUT 180)
    endif()
  endif()
  # Reuse trajcat_nn's libtorch precompiled header (it is built with -fPIC).
  set(torch_globs)
  foreach(torch_area nn codec policy eval)
    list(APPEND torch_globs ${CMAKE_CURRENT_SOURCE_DIR}/${torch_area}/*_test.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/${torch_area}/*_longtest.cpp)
  endforeach()
  file(GLOB torch_tests CONFIGURE_DEPENDS ${torch_globs})
  foreach(source ${torch_tests})
    get_filename_component(name ${source} NAME_WE)
    get_filename_component(area_dir ${source} DIRECTORY)
    get_filename_component(area ${area_dir} NAME)
    target_compile_options(trajcat_${area}_${name} PRIVATE -fPIC -Wall -Wextra)
    target_precompile_headers(trajcat_${area}_${name} REUSE_FROM trajcat_nn)
  endforeach()
endif()
# CLI tests of the libtorch commands need a binary built with them.
if(TARGET trajcat_codec)
  set(torch_cli_tests)
else()
  set(torch_cli_tests tokenizer_cli_test.cpp policy_cli_test.cpp bench_codecs_cli_test.cpp
                      timestamps_cli_test.cpp distributed_cli_test.cpp hostile_torch_cli_test.cpp)
endif()
trajcat_add_tests(tools DEPS trajcat_data nlohmann_json::nlohmann_json EXCLUDE ${torch_cli_tests})
# The CLI tests run the built binary.
foreach(t trajcat_tools_cli_test trajcat_tools_omp_defaults_cli_test trajcat_tools_front_binary_cli_test
          trajcat_tools_tokenizer_cli_test trajcat_tools_policy_cli_test
          trajcat_tools_bench_codecs_cli_test trajcat_tools_timestamps_cli_test
          trajcat_tools_distributed_cli_test trajcat_sim_cli_test trajcat_tools_hostile_cli_test
          trajcat_tools_hostile_torch_cli_test)
  if(TARGET ${t})
    add_dependencies(${t} trajcat)
  endif()
endforeach()
