find_package(benchmark REQUIRED)

add_executable(trajcat_load_bench load_bench.cpp)
target_link_libraries(trajcat_load_bench PRIVATE trajcat_data benchmark::benchmark)
target_compile_definitions(trajcat_load_bench PRIVATE TRAJCAT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(trajcat_load_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

add_executable(trajcat_sim_bench sim_bench.cpp)
target_link_libraries(trajcat_sim_bench PRIVATE trajcat_sim benchmark::benchmark)
set_target_properties(trajcat_sim_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

if(TRAJCAT_WITH_TORCH)
  add_executable(trajcat_codec_bench codec_bench.cpp)
  target_link_libraries(trajcat_codec_bench PRIVATE trajcat_codec benchmark::benchmark)
  set_target_properties(trajcat_codec_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endif()
