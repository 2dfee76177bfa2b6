# Controllers see only core (signals, parameters): never models or engines.
add_library(lb_controllers STATIC registry.cc loops.cc output_limits.cc incremental.cc pid/pid.cc
                                  pid_velocity/pid_velocity.cc tdc/tdc.cc open_loop/open_loop.cc
                                  nctf/nctf.cc relay/relay.cc
                                  skyhook/skyhook.cc task_pd/task_pd.cc
                                  virtual_wall/virtual_wall.cc mrpid/mrpid.cc
                                  mrpid/wavelet_bank.cc wavenet_pid/wavenet_pid.cc
                                  plugin/plugin_controller.cc
                                  discrete_tf/discrete_tf.cc)
target_include_directories(lb_controllers PUBLIC ${LB_ROOT})
target_link_libraries(lb_controllers PUBLIC lb_core ${CMAKE_DL_LIBS})

# The plugin C ABI (header only), for plugins built against the bench: in the build tree as
# lb_plugin_abi, installed as the exported target loopbench::plugin_abi of
# `find_package(loopbench)` (<prefix>/lib/cmake/loopbench) with the header in
# <prefix>/include/loopbench/.
add_library(lb_plugin_abi INTERFACE)
target_include_directories(
  lb_plugin_abi INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/plugin>
                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/loopbench>)
set_target_properties(lb_plugin_abi PROPERTIES EXPORT_NAME plugin_abi)
install(FILES plugin/loopbench_plugin.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/loopbench)
install(TARGETS lb_plugin_abi EXPORT loopbenchTargets)
install(EXPORT loopbenchTargets NAMESPACE loopbench::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/loopbench)
include(CMakePackageConfigHelpers)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/loopbenchConfig.cmake
     "# loopbench: the plugin ABI target loopbench::plugin_abi (controllers/plugin).\n"
     "include(\"\${CMAKE_CURRENT_LIST_DIR}/loopbenchTargets.cmake\")\n"
     "set(LOOPBENCH_PLUGIN_ABI_VERSION 1)\n")
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/loopbenchConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/loopbenchConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/loopbenchConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/loopbench)


# `python` controllers: an embedded interpreter (pybind11) with NumPy. Required, so that the
# feature never disappears silently: bench/quickstart installs python3-dev, python3-numpy and
# pybind11-dev.
# The Debian system Python (whose python3-numpy and libpython3 the quickstart installs) comes
# before any other python3 on PATH (pyenv, conda), whose NumPy or libpython may be missing;
# -DPython3_EXECUTABLE=... chooses another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python that python controllers embed")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Embed NumPy)
if(NOT Python3_Development.Embed_FOUND OR NOT Python3_NumPy_FOUND)
  message(FATAL_ERROR
          "loopbench needs Python 3 (embeddable) with NumPy for `python` controllers: install "
          "python3-dev and python3-numpy (Debian; bench/quickstart installs them), or point "
          "CMake at a Python that has both with -DPython3_EXECUTABLE=/path/to/python3")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR
          "loopbench needs pybind11 for `python` controllers: install pybind11-dev (Debian; "
          "bench/quickstart installs it)")
endif()
target_sources(lb_controllers PRIVATE python/python_controller.cc)
# pybind11's types are hidden; so is this file's (a static library: nothing is exported anyway).
set_source_files_properties(python/python_controller.cc PROPERTIES COMPILE_OPTIONS
                            -fvisibility=hidden)
target_link_libraries(lb_controllers PRIVATE pybind11::embed)
