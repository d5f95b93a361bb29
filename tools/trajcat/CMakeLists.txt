add_executable(trajcat main.cpp)
target_link_libraries(trajcat PRIVATE trajcat_data CLI11::CLI11)
set_target_properties(trajcat PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
