cmake_minimum_required(VERSION 3.18)
project(trajcat VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(TRAJCAT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TRAJCAT_BUILD_TESTS "Build the googletest suites" ON)
option(TRAJCAT_BUILD_BENCH "Build the Google Benchmark programs" ON)
# libFuzzer executables (fuzz/): needs clang (e.g. CC=clang-14 CXX=clang++-14); bench/fuzz.sh
# configures such a build in build-fuzz/ with TRAJCAT_WITH_TORCH=OFF.
option(TRAJCAT_FUZZ "Build the libFuzzer targets with AddressSanitizer (clang only)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

if(TRAJCAT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(TRAJCAT_ARM_ASSERTS)  # core/internal_assert.h, also in Release
endif()

if(TRAJCAT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TRAJCAT_FUZZ needs clang (libFuzzer); configure with CXX=clang++-14")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address)
  add_compile_definitions(TRAJCAT_ARM_ASSERTS)
endif()

include(cmake/Dependencies.cmake)
include(cmake/TrajcatTargets.cmake)
include(cmake/OmpDefaults.cmake)

# Library areas (DESIGN.md §2). Each area is one static library built from src/<area>/*.cpp.
trajcat_add_area(core DEPS nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt ZLIB::ZLIB
                 OpenSSL::Crypto)
trajcat_add_area(data DEPS trajcat_core trajcat::compression trajcat::hdf5 ${CMAKE_DL_LIBS})
# FFmpeg's headers only: src/data/ffmpeg_library.cpp loads the libraries at the first video read.
target_include_directories(trajcat_data PRIVATE ${FFMPEG_INCLUDE_DIRS})
trajcat_add_area(sim DEPS trajcat_data mujoco::mujoco PkgConfig::OSMESA PNG::PNG)
# Arrow's parquet where the system has it (never on Debian 12): ParquetFile then decodes through
# it (src/data/parquet_arrow.cpp, empty without TRAJCAT_WITH_ARROW_PARQUET).
if(Parquet_FOUND)
  if(TARGET Parquet::parquet_shared)
    target_link_libraries(trajcat_data PUBLIC Parquet::parquet_shared)
  else()
    target_link_libraries(trajcat_data PUBLIC Parquet::parquet_static)
  endif()
  target_compile_definitions(trajcat_data PRIVATE TRAJCAT_WITH_ARROW_PARQUET)
endif()

# Neural-network areas need libtorch. One precompiled header of the libtorch parts they use,
# built once by trajcat_nn and reused by trajcat_codec and the nn/codec tests.
if(TRAJCAT_WITH_TORCH)
  trajcat_add_area(nn DEPS trajcat_core ${TORCH_LIBRARIES})
  if(TRAJCAT_GOMP_LIBRARY)  # nn/inference_threads.cpp calls the OpenMP runtime libtorch uses
    target_link_libraries(trajcat_nn PUBLIC ${TRAJCAT_GOMP_LIBRARY})
  endif()
  # oneDNN's GEMM for nn::linear (src/nn/onednn_gemm.h): libtorch links Debian's oneDNN already,
  # libdnnl-dev adds its header.
  # Debian's dnnl-config.cmake requires OpenCL (its GPU runtime) and fails the configuration
  # without it, so it is only asked for when OpenCL is there (ocl-icd-opencl-dev).
  find_package(OpenCL QUIET)
  if(OpenCL_FOUND)
    find_package(dnnl CONFIG QUIET)
  endif()
  if(dnnl_FOUND)
    target_link_libraries(trajcat_nn PRIVATE DNNL::dnnl)
    set_property(SOURCE src/nn/onednn_gemm.cpp APPEND PROPERTY COMPILE_DEFINITIONS
                 TRAJCAT_WITH_ONEDNN)
  else()
    message(STATUS "oneDNN not found (libdnnl-dev): nn::linear uses libtorch's BLAS")
  endif()
  # at::parallel_for is an OpenMP region in ATen's header only when the file is built with
  # OpenMP; without it the fused attention, RMSNorm and rotation kernels and the split inference
  # products (nn/linear.h) would run on one thread.
  set_source_files_properties(src/nn/fused_attention.cpp src/nn/fused_rms_norm.cpp
                              src/nn/fused_rotary.cpp src/nn/small_gemm.cpp PROPERTIES
                              COMPILE_OPTIONS -fopenmp SKIP_PRECOMPILE_HEADERS ON)
  # The fused AdamW step also needs sqrt without errno to vectorize its update loop.
  set_source_files_properties(src/nn/adamw_step.cpp PROPERTIES
                              COMPILE_OPTIONS "-fopenmp;-fno-math-errno" SKIP_PRECOMPILE_HEADERS ON)
  trajcat_add_area(codec DEPS trajcat_nn trajcat_data)
  target_precompile_headers(trajcat_nn PRIVATE <ATen/ATen.h> <torch/nn/module.h>
    <torch/nn/modules/linear.h> <torch/nn/modules/embedding.h> <torch/nn/init.h>
    <torch/autograd.h> <torch/optim/adamw.h>)
  target_precompile_headers(trajcat_codec REUSE_FROM trajcat_nn)
  trajcat_add_area(policy DEPS trajcat_codec)
  trajcat_add_area(eval DEPS trajcat_policy trajcat_sim)
  target_precompile_headers(trajcat_policy REUSE_FROM trajcat_nn)
  target_precompile_headers(trajcat_eval REUSE_FROM trajcat_nn)
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/codec/cat_config.cpp
                              PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
  # Only nn/distributed.cpp sees c10d (cmake/Dependencies.cmake detects it).
  if(TRAJCAT_HAVE_C10D)
    set(c10d_defs TRAJCAT_WITH_C10D USE_C10D_GLOO)
    if(TRAJCAT_HAVE_NCCL)
      list(APPEND c10d_defs TRAJCAT_WITH_NCCL USE_C10D_NCCL)
    endif()
    set_source_files_properties(${PROJECT_SOURCE_DIR}/src/nn/distributed.cpp PROPERTIES
                                SKIP_PRECOMPILE_HEADERS ON COMPILE_DEFINITIONS "${c10d_defs}")
  endif()
endif()

# Serving: the gRPC policy server, the robot-side client runtime, eval through the network.
if(TRAJCAT_HAVE_SERVE)
  include(cmake/ServeProto.cmake)
  # No precompiled header from trajcat_nn: gRPC's -pthread defines _REENTRANT, which makes it
  # unusable; only three files of the area see libtorch.
  trajcat_add_area(serve DEPS trajcat_eval trajcat_serve_proto)
endif()

add_subdirectory(tools/trajcat)
add_subdirectory(python)
add_subdirectory(fuzz)

if(TRAJCAT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TRAJCAT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
