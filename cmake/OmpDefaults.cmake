# trajcat_use_omp_defaults(<executable>): OpenMP waits passively unless OMP_WAIT_POLICY or
# GOMP_SPINCOUNT is set (src/runtime/omp_defaults.c: sets the variable and re-executes the
# program before main when neither is set). --no-as-needed keeps the library's entry.
find_library(TRAJCAT_GOMP_LIBRARY NAMES gomp libgomp.so.1)
add_library(trajcat_omp_defaults SHARED ${PROJECT_SOURCE_DIR}/src/runtime/omp_defaults.c)
set_target_properties(trajcat_omp_defaults PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

function(trajcat_use_omp_defaults target)
  if(TRAJCAT_GOMP_LIBRARY)
    target_link_libraries(${target} PRIVATE "-Wl,--no-as-needed" ${TRAJCAT_GOMP_LIBRARY}
                                            trajcat_omp_defaults "-Wl,--as-needed")
  else()
    target_link_libraries(${target} PRIVATE "-Wl,--no-as-needed" trajcat_omp_defaults
                                            "-Wl,--as-needed")
  endif()
endfunction()
