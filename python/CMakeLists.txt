# build/python is the import root of the Python package: this directory's trajcat/ package is
# copied there, beside the module trajcat/_core (pybind11, src/) and the generated serving
# modules trajcat/serve/v1/ (cmake/ServeProto.cmake).
file(GLOB_RECURSE py_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/trajcat/*.py)
set(py_copies)
foreach(source ${py_sources})
  file(RELATIVE_PATH relative ${CMAKE_CURRENT_SOURCE_DIR} ${source})
  add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/python/${relative}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source}
                             ${PROJECT_BINARY_DIR}/python/${relative}
                     DEPENDS ${source})
  list(APPEND py_copies ${PROJECT_BINARY_DIR}/python/${relative})
endforeach()
add_custom_target(trajcat_python_sources ALL DEPENDS ${py_copies})

if(TRAJCAT_HAVE_PYTHON)
  file(GLOB binding_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  # NO_EXTRAS: no link-time optimization over the static libraries (minutes of linking).
  pybind11_add_module(trajcat_python_core MODULE NO_EXTRAS ${binding_sources})
  target_link_libraries(trajcat_python_core PRIVATE trajcat_eval)
  target_compile_options(trajcat_python_core PRIVATE -Wall -Wextra)
  set_target_properties(trajcat_python_core PROPERTIES OUTPUT_NAME _core
                        LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/trajcat)
endif()
