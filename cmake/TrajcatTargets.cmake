# trajcat_add_area(<area> DEPS ...): static library trajcat_<area> from src/<area>/*.cpp with the
# public headers under include/. Globbing keeps CMake edits out of adding a file to an area.
function(trajcat_add_area area)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${area}/*.cpp)
  add_library(trajcat_${area} STATIC ${sources})
  target_include_directories(trajcat_${area} PUBLIC ${PROJECT_SOURCE_DIR}/include
                                             PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(trajcat_${area} PUBLIC ${ARG_DEPS})
  target_compile_options(trajcat_${area} PRIVATE -Wall -Wextra)
  set_target_properties(trajcat_${area} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
