# Core: signals, strict configuration archives, seeded generators, errors, the version. Depends
# on nothing of the project.
add_library(lb_core STATIC signal.cc params.cc version.cc)
target_include_directories(lb_core PUBLIC ${LB_ROOT})
target_link_libraries(lb_core PUBLIC fmt::fmt PkgConfig::TOMLPP Eigen3::Eigen)

# The version from one place: the project version and the git commit, in one header generated
# at every build (version_header.cmake) and read by version.cc only.
set(lb_version_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_target(lb_version_header
                  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${LB_ROOT} -DVERSION=${PROJECT_VERSION}
                          -DOUTPUT=${lb_version_dir}/lb_version.h
                          -P ${CMAKE_CURRENT_SOURCE_DIR}/version_header.cmake
                  BYPRODUCTS ${lb_version_dir}/lb_version.h
                  VERBATIM)
add_dependencies(lb_core lb_version_header)
target_include_directories(lb_core PRIVATE ${lb_version_dir})
