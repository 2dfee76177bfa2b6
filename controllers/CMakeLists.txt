# Controllers see only core (signals, parameters): never models or engines.
add_library(lb_controllers STATIC registry.cc loops.cc output_limits.cc incremental.cc pid/pid.cc
                                  pid_velocity/pid_velocity.cc tdc/tdc.cc open_loop/open_loop.cc
                                  nctf/nctf.cc relay/relay.cc
                                  skyhook/skyhook.cc task_pd/task_pd.cc
                                  virtual_wall/virtual_wall.cc mrpid/mrpid.cc
                                  mrpid/wavelet_bank.cc wavenet_pid/wavenet_pid.cc
                                  plugin/plugin_controller.cc)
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
