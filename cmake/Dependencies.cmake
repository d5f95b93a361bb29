# System dependencies (installed by scripts/setup.sh from Debian packages).
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)

# Simulation (sim area): MuJoCo, OSMesa for offscreen rendering, libpng for frames.
find_package(mujoco REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# LeRobot video features (src/data/video.cpp): Debian's libavformat-dev, libavcodec-dev,
# libswscale-dev, libavutil-dev.
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
find_package(PNG REQUIRED)

# libtorch: the neural-network areas (nn, codec, policy) link it; the data layer does not.
# TRAJCAT_WITH_TORCH=OFF (or CMAKE_DISABLE_FIND_PACKAGE_Torch) builds the torch-free areas only.
option(TRAJCAT_WITH_TORCH "Build the neural-network areas and commands (needs libtorch)" ON)
if(CMAKE_DISABLE_FIND_PACKAGE_Torch)
  set(TRAJCAT_WITH_TORCH OFF)
endif()
if(TRAJCAT_WITH_TORCH)
  find_package(Torch REQUIRED)
endif()

# Data-parallel training (nn/distributed.h) uses libtorch's c10d: ProcessGroupGloo needs the Gloo
# headers (Debian: libgloo-dev) and a libtorch that exports c10d (Debian's libtorch_cpu.so does).
# Detected here; without it the build succeeds and --nproc / WORLD_SIZE > 1 give a clear error.
option(TRAJCAT_WITH_DISTRIBUTED "Data-parallel training on c10d (Gloo; NCCL with CUDA libtorch)" ON)
set(TRAJCAT_HAVE_C10D OFF)
set(TRAJCAT_HAVE_NCCL OFF)
if(TRAJCAT_WITH_TORCH AND TRAJCAT_WITH_DISTRIBUTED)
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_INCLUDES ${TORCH_INCLUDE_DIRS})
  set(CMAKE_REQUIRED_LIBRARIES ${TORCH_LIBRARIES})
  set(CMAKE_REQUIRED_DEFINITIONS -DUSE_C10D_GLOO)
  set(CMAKE_REQUIRED_QUIET ON)
  check_cxx_source_compiles([=[
    #include <torch/csrc/distributed/c10d/FileStore.hpp>
    #include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
    #include <torch/csrc/distributed/c10d/TCPStore.hpp>
    int main() {
      auto store = c10::make_intrusive<c10d::FileStore>("/nonexistent", 1);
      auto pg = c10::make_intrusive<c10d::ProcessGroupGloo>(store, 0, 1);
      return pg->getSize();
    }]=] TRAJCAT_C10D_GLOO_LINKS)
  if(TRAJCAT_C10D_GLOO_LINKS)
    set(TRAJCAT_HAVE_C10D ON)
    check_cxx_source_compiles([=[
      #include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
      int main() { return c10d::ProcessGroupNCCL::Options::create() ? 0 : 1; }]=]
      TRAJCAT_C10D_NCCL_LINKS)
    if(TRAJCAT_C10D_NCCL_LINKS)
      set(TRAJCAT_HAVE_NCCL ON)
    endif()
  endif()
  unset(CMAKE_REQUIRED_INCLUDES)
  unset(CMAKE_REQUIRED_LIBRARIES)
  unset(CMAKE_REQUIRED_DEFINITIONS)
  unset(CMAKE_REQUIRED_QUIET)
  message(STATUS "c10d distributed training: Gloo ${TRAJCAT_HAVE_C10D}, NCCL ${TRAJCAT_HAVE_NCCL}")
endif()

# Compression codecs used by the parquet and zarr readers.
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(BLOSC REQUIRED IMPORTED_TARGET blosc)
find_package(ZLIB REQUIRED)
# SHA-256 of files (core/file_digest.h): libcrypto, already a dependency of gRPC.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_library(SNAPPY_LIBRARY NAMES snappy REQUIRED)
find_path(SNAPPY_INCLUDE_DIR NAMES snappy-c.h REQUIRED)

add_library(trajcat_compression INTERFACE)
target_link_libraries(trajcat_compression INTERFACE PkgConfig::ZSTD PkgConfig::BLOSC ZLIB::ZLIB
                                                    ${SNAPPY_LIBRARY})
target_include_directories(trajcat_compression INTERFACE ${SNAPPY_INCLUDE_DIR})
add_library(trajcat::compression ALIAS trajcat_compression)

add_library(trajcat_hdf5 INTERFACE)
target_link_libraries(trajcat_hdf5 INTERFACE ${HDF5_C_LIBRARIES})
target_include_directories(trajcat_hdf5 INTERFACE ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(trajcat_hdf5 INTERFACE ${HDF5_C_DEFINITIONS})
add_library(trajcat::hdf5 ALIAS trajcat_hdf5)

# Prefer Arrow's parquet where the system has it (Debian 12 does not ship it).
find_package(Parquet CONFIG QUIET)
if(Parquet_FOUND)
  message(STATUS "Arrow parquet found: the LeRobot reader uses it")
else()
  message(STATUS "Arrow parquet not found: the LeRobot reader uses trajcat's own parquet reader")
endif()

# Serving (serve area, `trajcat serve`, `trajcat eval --server`): gRPC + protobuf from Debian
# (libgrpc++-dev, protobuf-compiler-grpc). Without them the build succeeds without the area.
option(TRAJCAT_WITH_SERVE "Build the gRPC policy server and client (needs libgrpc++-dev)" ON)
set(TRAJCAT_HAVE_SERVE OFF)
if(TRAJCAT_WITH_TORCH AND TRAJCAT_WITH_SERVE)
  find_package(Protobuf QUIET)
  find_package(gRPC CONFIG QUIET)
  if(Protobuf_FOUND AND gRPC_FOUND AND TARGET gRPC::grpc_cpp_plugin)
    set(TRAJCAT_HAVE_SERVE ON)
  else()
    message(STATUS "trajcat: gRPC or protobuf not found; building without the serve area")
  endif()
endif()

# The Python module (python/, `import trajcat`): pybind11 from Debian (pybind11-dev) against
# Debian's python3 (/usr/bin/python3, where python3-numpy and python3-grpcio live).
option(TRAJCAT_WITH_PYTHON "Build the pybind11 module trajcat._core (needs pybind11-dev)" ON)
set(TRAJCAT_HAVE_PYTHON OFF)
if(TRAJCAT_WITH_TORCH AND TRAJCAT_WITH_PYTHON)
  if(NOT PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python for the trajcat module")
  endif()
  find_package(pybind11 CONFIG QUIET)
  if(pybind11_FOUND)
    set(TRAJCAT_HAVE_PYTHON ON)
  else()
    message(STATUS "trajcat: pybind11 not found; building without the Python module")
  endif()
endif()
