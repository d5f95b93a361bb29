file(GLOB trajcat_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# Commands over the neural-network areas need libtorch.
set(trajcat_torch_commands ${CMAKE_CURRENT_SOURCE_DIR}/train_tokenizer_command.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/tokenizer_commands.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/bench_codecs_command.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/fit_codec_command.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/train_policy_command.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/eval_command.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/experiment_command.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/training_checks.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/distributed_flags.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/device_flag.cpp)
if(NOT TRAJCAT_WITH_TORCH)
  list(REMOVE_ITEM trajcat_cli_sources ${trajcat_torch_commands})
endif()
if(NOT TRAJCAT_HAVE_SERVE)
  list(REMOVE_ITEM trajcat_cli_sources ${CMAKE_CURRENT_SOURCE_DIR}/serve_command.cpp)
endif()

# trajcat-full: every command (libtorch, MuJoCo, HDF5, ...; ~300 shared libraries, about a
# second to start).
add_executable(trajcat-full ${trajcat_cli_sources})
target_link_libraries(trajcat-full PRIVATE trajcat_data trajcat_sim CLI11::CLI11)
if(TRAJCAT_WITH_TORCH)
  target_link_libraries(trajcat-full PRIVATE trajcat_codec trajcat_policy trajcat_eval)
  target_compile_definitions(trajcat-full PRIVATE TRAJCAT_WITH_TORCH)
endif()
if(TRAJCAT_HAVE_SERVE)
  target_link_libraries(trajcat-full PRIVATE trajcat_serve)
  target_compile_definitions(trajcat-full PRIVATE TRAJCAT_WITH_SERVE)
endif()
target_compile_options(trajcat-full PRIVATE -Wall -Wextra)
trajcat_use_omp_defaults(trajcat-full)

# trajcat: the front users run. The data commands only (no libtorch, no MuJoCo), so --version,
# inspect, convert and resample start in milliseconds; it executes trajcat-full for the rest
# (full_binary.h). Building it builds both.
set(trajcat_front_sources main.cpp full_binary.cpp inspect_command.cpp convert_command.cpp
                          load_flags.cpp flag_checks.cpp list_flags.cpp)
list(TRANSFORM trajcat_front_sources PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
add_executable(trajcat ${trajcat_front_sources})
target_link_libraries(trajcat PRIVATE trajcat_data CLI11::CLI11)
target_compile_definitions(trajcat PRIVATE TRAJCAT_FRONT)
target_compile_options(trajcat PRIVATE -Wall -Wextra)
add_dependencies(trajcat trajcat-full)
set_target_properties(trajcat trajcat-full PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
