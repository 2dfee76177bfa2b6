# Benchmarks: programs that print speed figures (not tests).
add_executable(loop_benchmark loop_benchmark.cc)
target_link_libraries(loop_benchmark PRIVATE lb_run)
target_compile_definitions(loop_benchmark PRIVATE LB_SOURCE_DIR="${LB_ROOT}")

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render_benchmark.cmake AND TARGET lb_renders)
  include(${CMAKE_CURRENT_SOURCE_DIR}/render_benchmark.cmake)
endif()

# ns per Controller::Step of every registered controller (controller_benchmark.cc).
add_executable(controller_benchmark controller_benchmark.cc)
target_link_libraries(controller_benchmark PRIVATE lb_controllers)
target_compile_definitions(controller_benchmark PRIVATE LB_SOURCE_DIR="${LB_ROOT}")
