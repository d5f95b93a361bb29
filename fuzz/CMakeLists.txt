# Fuzz targets (fuzz/targets.h) and their seeds (fuzz/seeds.h), built into a library that the
# unit suite's corpus replay links (any compiler), and, with TRAJCAT_FUZZ=ON (clang with
# libFuzzer, see bench/fuzz.sh), into one libFuzzer executable per target under build*/fuzz/.
# The tests' parquet writer makes the parquet seeds; tests/ links the same library.
add_library(trajcat_parquet_test_writer STATIC
            ${PROJECT_SOURCE_DIR}/tests/support/parquet_test_writer.cpp)
target_include_directories(trajcat_parquet_test_writer PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(trajcat_parquet_test_writer PRIVATE trajcat::compression)

file(GLOB trajcat_fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/targets/*.cpp)
add_library(trajcat_fuzz_targets STATIC ${trajcat_fuzz_sources} seeds.cpp)
target_include_directories(trajcat_fuzz_targets PUBLIC ${PROJECT_SOURCE_DIR}
                           PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(trajcat_fuzz_targets PUBLIC trajcat_data PRIVATE trajcat_parquet_test_writer)
target_compile_options(trajcat_fuzz_targets PRIVATE -Wall -Wextra)

add_executable(trajcat_fuzz_seeds make_seeds_main.cpp)
target_link_libraries(trajcat_fuzz_seeds PRIVATE trajcat_fuzz_targets)
set_target_properties(trajcat_fuzz_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)

if(TRAJCAT_FUZZ)
  foreach(target parquet lerobot_meta hdf5 hdf5_worker zarr csv checkpoint dataset_wire)
    add_executable(fuzz_${target} libfuzzer_main.cpp)
    target_compile_definitions(fuzz_${target} PRIVATE TRAJCAT_FUZZ_TARGET=${target})
    target_link_libraries(fuzz_${target} PRIVATE trajcat_fuzz_targets)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  endforeach()
endif()
