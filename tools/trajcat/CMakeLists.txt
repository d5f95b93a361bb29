file(GLOB trajcat_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# Commands over the neural-network areas need libtorch.
set(trajcat_torch_commands ${CMAKE_CURRENT_SOURCE_DIR}/train_tokenizer_command.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/tokenizer_commands.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/bench_codecs_command.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/train_policy_command.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/eval_command.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/experiment_command.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/training_checks.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/distributed_flags.cpp)
if(NOT TRAJCAT_WITH_TORCH)
  list(REMOVE_ITEM trajcat_cli_sources ${trajcat_torch_commands})
endif()
add_executable(trajcat ${trajcat_cli_sources})
target_link_libraries(trajcat PRIVATE trajcat_data trajcat_sim CLI11::CLI11)
if(TRAJCAT_WITH_TORCH)
  target_link_libraries(trajcat PRIVATE trajcat_codec trajcat_policy trajcat_eval)
  target_compile_definitions(trajcat PRIVATE TRAJCAT_WITH_TORCH)
endif()
target_compile_options(trajcat PRIVATE -Wall -Wextra)
trajcat_use_omp_defaults(trajcat)
set_target_properties(trajcat PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
